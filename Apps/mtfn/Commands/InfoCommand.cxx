// mtfn info: what this build is and where it finds its resources.
#include "CommandSupport.h"

#include <iostream>

namespace mtfn::cli {
namespace {
void addInfoCommand(CLI::App& app) {
  auto* sub = app.add_subcommand("info", "Print the version and the resources folder in use");
  sub->callback([] { std::cout << "mtfn " << MTFN_VERSION << "\nresources: " << resourcesDir() << "\n"; });
}
const CommandRegistration reg{"info", &addInfoCommand};
} // namespace
} // namespace mtfn::cli

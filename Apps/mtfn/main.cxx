// mtfn: command-line front end of the MTFluoroNav engine.
// Exit codes: 0 ok, 1 usage error, 2 invalid input, 3 processing failed,
// 4 result produced but flagged (Docs/Formats.md).
#include "CommandSupport.h"

#include "Core/Error.h"

#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  using namespace mtfn::cli;
  CLI::App app{
      "MTFluoroNav: magnetic-tracking-assisted fluoroscopy navigation engine.\n"
      "Exit codes: 0 ok, 1 usage error, 2 invalid input, 3 processing failed, 4 flagged result."};
  app.set_version_flag("--version", std::string("mtfn ") + MTFN_VERSION);
  app.require_subcommand(1);
  addRegisteredCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? Ok : Usage;
  } catch (const mtfn::InputError& e) {
    std::cerr << "mtfn: error: " << e.what() << std::endl;
    return InvalidInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // A folder that cannot be made or a file that cannot be moved: the path given is at fault.
    std::cerr << "mtfn: error: " << e.path1().string() << ": " << e.code().message() << std::endl;
    return InvalidInput;
  } catch (const mtfn::ProcessingError& e) {
    std::cerr << "mtfn: failed: " << e.what() << std::endl;
    return ProcessingFailed;
  } catch (const std::exception& e) {
    std::cerr << "mtfn: failed: " << e.what() << std::endl;
    return ProcessingFailed;
  }
  return exitCode();
}

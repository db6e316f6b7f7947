// The registration experiments' CSV rows (Evaluation parseStudyCsvLine, read back by
// IO/StudyCsv to resume a run): each line of the input. A line that does not parse is
// nullopt (the row is run again); nothing may throw.
#include "Evaluation/RegistrationStudy.h"
#include "FuzzTarget.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  for (std::string line; std::getline(in, line);) {
    try {
      const auto row = mtfn::parseStudyCsvLine(line);
      if (row)
        mtfn::fuzz::require(mtfn::methodName(row->method) != "?" && mtfn::statusName(row->status) != "?",
                            "parseStudyCsvLine", "a known method and status");
    } catch (const std::exception& e) {
      mtfn::fuzz::finding(std::string("parseStudyCsvLine threw ") + typeid(e).name() + ": " + e.what());
    }
  }
  return 0;
}

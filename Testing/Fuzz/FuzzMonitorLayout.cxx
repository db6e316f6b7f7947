// Monitor layouts (IO/MonitorLayoutIO readMonitorLayout): regions, fields, their patterns.
#include "FuzzTarget.h"
#include "IO/MonitorLayoutIO.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::MonitorLayout l;
  if (mtfn::fuzz::returnsOrInputError("readMonitorLayout", [&] { l = mtfn::readMonitorLayout(in, "layout.json"); }))
    mtfn::fuzz::require(mtfn::monitorLayoutProblem(l).empty(), "readMonitorLayout", "a valid layout");
  return 0;
}

// Pose CSV (IO/PoseCsv readPoseCsv): tool poses as 16 (or timestamp + 16) numbers a line.
#include "FuzzTarget.h"
#include "IO/PoseCsv.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::PoseTable t;
  if (mtfn::fuzz::returnsOrInputError("readPoseCsv", [&] { t = mtfn::readPoseCsv(in, "poses.csv"); })) {
    mtfn::fuzz::require(t.timestamps.empty() || t.timestamps.size() == t.poses.size(), "readPoseCsv",
                        "one timestamp per pose");
    for (const auto& T : t.poses)
      mtfn::fuzz::require(mtfn::rigidTransformProblem(T, 1e-2).empty(), "readPoseCsv", "rigid poses");
  }
  return 0;
}

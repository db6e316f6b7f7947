// TrackerToFG.json (IO/CalibrationFiles readTrackerCalibration): mtfn-calibration/1.
#include "FuzzTarget.h"
#include "IO/CalibrationFiles.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::TrackerCalibrationRecord r;
  if (mtfn::fuzz::returnsOrInputError("readTrackerCalibration",
                                      [&] { r = mtfn::readTrackerCalibration(in, "TrackerToFG.json"); }))
    mtfn::fuzz::require(mtfn::rigidTransformProblem(r.trackerToFG, 1e-3).empty(), "readTrackerCalibration",
                        "a rigid TrackerToFG");
  return 0;
}

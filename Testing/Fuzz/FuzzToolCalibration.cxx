// Tool tip calibrations (IO/CalibrationFiles readToolCalibration): mtfn-tool-calibration/1.
#include "FuzzTarget.h"
#include "IO/CalibrationFiles.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::ToolCalibrationRecord r;
  if (mtfn::fuzz::returnsOrInputError("readToolCalibration", [&] { r = mtfn::readToolCalibration(in, "tip.json"); }))
    mtfn::fuzz::require(mtfn::rigidTransformProblem(r.tipToTool, 1e-3).empty(), "readToolCalibration",
                        "a rigid tip transform");
  return 0;
}

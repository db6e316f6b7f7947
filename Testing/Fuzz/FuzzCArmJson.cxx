// carm.json (IO/CaseIO readCArm): the C-arm's detector and geometry.
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::CArmSpec c;
  if (mtfn::fuzz::returnsOrInputError("readCArm", [&] { c = mtfn::readCArm(in, "carm.json"); })) {
    mtfn::fuzz::require(c.width > 0 && c.height > 0, "readCArm", "image_size positive");
    mtfn::fuzz::require(c.sid > 0 && std::isfinite(c.sid), "readCArm", "sid finite and > 0");
    mtfn::fuzz::require(c.pixelSpacing.minCoeff() > 0 && c.pixelSpacing.allFinite(), "readCArm",
                        "pixel_spacing finite and > 0");
    mtfn::fuzz::require(!c.sod || (*c.sod > 0 && *c.sod < c.sid), "readCArm", "0 < sod < sid");
  }
  return 0;
}

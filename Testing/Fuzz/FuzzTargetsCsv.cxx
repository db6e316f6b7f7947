// targets.csv (IO/CaseIO readTargets): the evaluation points x,y,z (mm, Patient).
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  std::vector<mtfn::Vec3> points;
  if (mtfn::fuzz::returnsOrInputError("readTargets", [&] { points = mtfn::readTargets(in, "targets.csv"); }))
    for (const auto& p : points) mtfn::fuzz::require(p.allFinite(), "readTargets", "finite points");
  return 0;
}

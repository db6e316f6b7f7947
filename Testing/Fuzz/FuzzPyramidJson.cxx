// pyramid.json (IO/CaseIO readPyramid): the calibration pyramid's spheres and steps.
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::PyramidDefinition p;
  if (mtfn::fuzz::returnsOrInputError("readPyramid", [&] { p = mtfn::readPyramid(in, "pyramid.json"); }))
    mtfn::fuzz::require(!p.spheres.empty(), "readPyramid", "at least one sphere");
  return 0;
}

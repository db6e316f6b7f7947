// frame.json (IO/CaseIO readFrame): the mounting frame's fiducials and plates.
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::FrameDefinition f;
  if (mtfn::fuzz::returnsOrInputError("readFrame", [&] { f = mtfn::readFrame(in, "frame.json"); })) {
    mtfn::fuzz::require(!f.fiducials.empty(), "readFrame", "at least one fiducial");
    for (const auto& d : f.fiducials)
      mtfn::fuzz::require(d.diameter > 0 && d.center.allFinite(), "readFrame", "finite centres, diameters > 0");
  }
  return 0;
}

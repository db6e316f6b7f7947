// result.json (IO/CaseIO readResult): a pose or registration result.
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::RegistrationResult r;
  if (mtfn::fuzz::returnsOrInputError("readResult", [&] { r = mtfn::readResult(in, "result.json"); })) {
    if (r.FGToSource)
      mtfn::fuzz::require(mtfn::rigidTransformProblem(*r.FGToSource, 1e-3).empty(), "readResult", "rigid FGToSource");
    if (r.P) mtfn::fuzz::require(r.P->allFinite(), "readResult", "finite P");
  }
  return 0;
}

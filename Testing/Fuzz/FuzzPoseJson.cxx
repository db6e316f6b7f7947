// The pose files of a case (IO/CaseIO): init.json and correction.json (readInitPose),
// truth.json (readTruth), pose.json (readPatientToSource) and the FGToSource of any file
// (readFGToSource). One input goes through all four readers.
#include "FuzzTarget.h"
#include "IO/CaseIO.h"

namespace {
void requireRigid(const mtfn::Mat4& T, const char* parser) {
  mtfn::fuzz::require(mtfn::rigidTransformProblem(T, 1e-3).empty(), parser, "a rigid transform");
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mtfn::fuzz::text(data, size);
  mtfn::Mat4 T;
  {
    std::istringstream in(text);
    if (mtfn::fuzz::returnsOrInputError("readInitPose", [&] { T = mtfn::readInitPose(in, "init.json"); }))
      requireRigid(T, "readInitPose");
  }
  {
    std::istringstream in(text);
    mtfn::CaseTruth t;
    if (mtfn::fuzz::returnsOrInputError("readTruth", [&] { t = mtfn::readTruth(in, "truth.json"); })) {
      requireRigid(t.FGToSource, "readTruth");
      requireRigid(t.PatientToSource, "readTruth");
    }
  }
  {
    std::istringstream in(text);
    if (mtfn::fuzz::returnsOrInputError("readPatientToSource", [&] { T = mtfn::readPatientToSource(in, "pose.json"); }))
      requireRigid(T, "readPatientToSource");
  }
  {
    std::istringstream in(text);
    if (mtfn::fuzz::returnsOrInputError("readFGToSource", [&] { T = mtfn::readFGToSource(in, "result.json"); }))
      requireRigid(T, "readFGToSource");
  }
  return 0;
}

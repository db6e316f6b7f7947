// Plus sequence metafile headers (IO/PlusSequence readPlusSequence): the per-frame
// transforms, their status and timestamps, up to the ElementDataFile line.
#include "FuzzTarget.h"
#include "IO/PlusSequence.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  mtfn::PlusSequence s;
  if (mtfn::fuzz::returnsOrInputError("readPlusSequence", [&] { s = mtfn::readPlusSequence(in, "seq.igs.mha"); })) {
    mtfn::fuzz::require(s.frameCount >= 0 && s.timestamps.size() == static_cast<size_t>(s.frameCount),
                        "readPlusSequence", "one timestamp per frame");
    for (const auto& [name, track] : s.transforms) {
      mtfn::fuzz::require(
          track.matrices.size() == static_cast<size_t>(s.frameCount) && track.status.size() == track.matrices.size(),
          "readPlusSequence", "one matrix and status per frame");
      std::vector<double> times;
      int skipped = 0;
      const auto poses = s.validPoses(name, &times, &skipped);
      mtfn::fuzz::require(poses.size() == times.size() && poses.size() + skipped == track.matrices.size(), "validPoses",
                          "valid + skipped = frames");
    }
  }
  return 0;
}

#pragma once
// Tracker data from Plus sequence metafiles (.igs.mha, .seq.mha, .mha; Docs/Formats.md): the
// text header only. Plus writes one line per frame field,
//   Seq_Frame0000_StylusToTrackerTransform = 16 numbers (row-major 4x4, mm)
//   Seq_Frame0000_StylusToTrackerTransformStatus = OK | INVALID | MISSING | ...
//   Seq_Frame0000_Timestamp = seconds
// and the number of frames is the last DimSize entry. Reading stops at the
// ElementDataFile line: the image data (raw or zlib) that follows is never loaded.
#include "Geometry/RigidTransform.h"

#include <istream>
#include <map>
#include <string>
#include <vector>

namespace mtfn {

/// One transform (for example "StylusToTracker" = T_Stylus^Tracker) over all frames.
struct PlusTransformTrack {
  std::vector<Mat4> matrices;      ///< per frame; identity where the frame lacks the field
  std::vector<std::string> status; ///< per frame: the status text, "OK" when the file has no
                                   ///< status field for a present matrix (Plus's convention),
                                   ///< "ABSENT" where the frame lacks the matrix
  bool valid(size_t frame) const { return status[frame] == "OK"; }
  size_t validCount() const;
};

struct PlusSequence {
  std::string path;
  int frameCount = 0;
  std::vector<double> timestamps; ///< s, per frame
  /// Transforms by name without the "Transform" suffix: "StylusToTracker", ...
  std::map<std::string, PlusTransformTrack> transforms;
  /// The valid (status OK) matrices of one transform with their timestamps; `skipped`
  /// receives the number of frames left out. InputError naming the file when the
  /// transform is absent (the message lists those present).
  std::vector<Mat4> validPoses(const std::string& name, std::vector<double>* times = nullptr,
                               int* skipped = nullptr) const;
};

/// Parse the header. InputError naming the file and the line (and field) for: no
/// ElementDataFile line, a matrix without exactly 16 numbers, a non-numeric entry, a
/// status-OK matrix that is not rigid (1e-3), a frame index outside DimSize, a frame
/// with no fields or no Timestamp, a duplicated field.
PlusSequence readPlusSequence(const std::string& path);
/// The same from the file's content (`name` stands for the file: messages, PlusSequence::path).
PlusSequence readPlusSequence(std::istream& in, const std::string& name);

/// Write a tracker-only sequence (no image data) in the same layout, for tests and for
/// exporting recordings; atomically.
void writePlusSequence(const PlusSequence& sequence, const std::string& path);

} // namespace mtfn

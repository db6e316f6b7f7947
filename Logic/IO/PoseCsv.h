#pragma once
// Tool poses as CSV, the plain-text alternative to a Plus sequence for calibration input:
//   header  m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33
//   or      timestamp,m00,...,m33          (timestamp in seconds)
// then one pose per line: the 4x4 T_Tool^Tracker row-major (mm). Blank lines are skipped.
// Every row must be a rigid transform (1e-3: trackers report single precision); invalid
// tracker frames are simply left out of such a file.
#include "Geometry/RigidTransform.h"

#include <istream>
#include <string>
#include <vector>

namespace mtfn {

struct PoseTable {
  std::vector<Mat4> poses;
  std::vector<double> timestamps; ///< s; empty when the file has no timestamp column
};

/// InputError naming the file and line for: a wrong header, a row without 16 (or 17)
/// numbers, a non-numeric or non-finite entry, a non-rigid matrix.
PoseTable readPoseCsv(const std::string& path);
/// The same from the file's content (`name` stands for the file in messages).
PoseTable readPoseCsv(std::istream& in, const std::string& name);

/// Writes the timestamp column when `timestamps` is not empty (then one per pose); atomically.
void writePoseCsv(const PoseTable& table, const std::string& path);

/// Valid poses of one tool from either kind of file, chosen by extension: ".mha" (Plus
/// sequence: .igs.mha, .seq.mha) or ".csv" (this format; `tool` is not used there).
/// `skipped` counts the Plus frames left out for a non-OK status.
struct TrackedPoses {
  PoseTable table;
  int skipped = 0;
};
TrackedPoses readTrackedPoses(const std::string& path, const std::string& tool);

} // namespace mtfn

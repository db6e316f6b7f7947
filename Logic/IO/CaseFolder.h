#pragma once
// An evaluation case folder (DESIGN.md §4) read into memory, and written by the simulator.
#include "Case/CaseData.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

struct EvaluationCase {
  std::string folder;
  std::string ctPath;          ///< ct.{nrrd,mha,nii.gz} or ct/ (possibly a symbolic link)
  CArmSpec carm;
  FrameDefinition frame;
  Mat4 initPatientToFG = Mat4::Identity();
  std::optional<CaseTruth> truth;
  std::vector<Vec3> targets;   ///< empty when targets.csv is absent
  cv::Mat fluoroLineIntegral;  ///< CV_32F, flipped and converted once, at input
};

/// Read a case folder. The CT itself is not loaded (it can be large and shared): read it
/// with readVolume(c.ctPath). Throws InputError naming the file at fault.
EvaluationCase readCase(const std::string& folder);

/// Path of the CT in a case folder, or "" when there is none.
std::string findCaseCT(const std::string& folder);

} // namespace mtfn

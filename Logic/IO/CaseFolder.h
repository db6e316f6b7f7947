#pragma once
// An evaluation case folder (Docs/Formats.md) read into memory, and written (by the simulator,
// the demo and the experiments' kept cases).
#include "Case/CaseData.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mtfn {

struct EvaluationCase {
  std::string folder;
  std::string ctPath; ///< ct.{nrrd,mha,nii.gz} or ct/ (possibly a symbolic link)
  CArmSpec carm;
  FrameDefinition frame;
  Mat4 initPatientToFG = Mat4::Identity();
  std::optional<CaseTruth> truth;
  std::vector<Vec3> targets;  ///< empty when targets.csv is absent
  cv::Mat fluoroLineIntegral; ///< CV_32F, flipped and converted once, at input
};

/// Read a case folder. The CT itself is not loaded (it can be large and shared): read it
/// with readVolume(c.ctPath). Throws InputError naming the file at fault.
EvaluationCase readCase(const std::string& folder);

/// Path of the CT in a case folder, or "" when there is none.
std::string findCaseCT(const std::string& folder);

/// What writeCase puts in a case folder: readCase's values, the fluoro image as stored.
struct CaseFolderContent {
  std::string ctPath; ///< the CT file or DICOM folder: linked (linkCaseCT), never copied
  CArmSpec carm;      ///< its intensity picks the fluoro file
  /// As stored: Display, the detector's counts (fluoro.png, 16 bits); LineIntegral, CV_32F
  /// line integrals (fluoro.mha, float).
  cv::Mat fluoro;
  /// When not empty: preview.png, this line-integral image windowed for people (Case/DisplayWindow.h).
  cv::Mat previewLineIntegral;
  FrameDefinition frame;
  Mat4 initPatientToFG = Mat4::Identity();
  std::optional<CaseTruth> truth;
  std::vector<Vec3> targets; ///< targets.csv (written even when empty: the header only)
  /// result_<name>.json each, e.g. one per registration method.
  std::vector<std::pair<std::string, RegistrationResult>> results;
};

/// Write a case folder (created if missing) that readCase reads back: the ct link,
/// fluoro.png or fluoro.mha (the other one removed, so the folder holds one fluoro),
/// carm.json, frame.json, init.json, truth.json, targets.csv, the results and the preview.
/// A new (or empty) folder is written as a temporary sibling and renamed into place, so it
/// appears whole or not at all; an existing case is rewritten file by file, each atomically.
/// Provenance (simulation.json, study.json) is the caller's.
void writeCase(const std::string& folder, const CaseFolderContent& content);

/// ct.<ext> (or ct/ for a DICOM folder) in the case folder `dir`: a relative symbolic link to
/// the CT, so that many cases share one file (earlier ct links there are replaced).
/// InputError for a CT file without an extension.
void linkCaseCT(const std::string& ctPath, const std::string& dir);

} // namespace mtfn

#pragma once
// The pose-robustness study (issue 11 item 5; `mtfn experiment pose-robustness`, results in
// Docs/Experiments-Pose.md): random valid frame layouts (Pose/FrameLayoutGenerator.h) seen
// from random C-arm geometries through the varied simulator (Simulation/ImagingVariations.h),
// the pose estimated without a prior as `mtfn pose` does, each view one row: the spheres in
// view, detected, matched, right and wrong labels, the refusal, the error of T_FG^Source and
// the time. Deterministic for a seed; each case is independent, so a run can resume.
// Units: mm, degrees, px; errors in the Source frame at the frame's centre.
#include "Case/CaseData.h"
#include "Pose/MatchReport.h"
#include "Simulation/ImagingVariations.h"
#include "Volume/Volume.h"

#include <cstdint>
#include <string>
#include <vector>

namespace mtfn {

struct PoseRobustnessOptions {
  int layouts = 2;        ///< random valid layouts (the study: >= 50)
  int viewsPerLayout = 5; ///< (the study: >= 20)
  std::uint64_t seed = 1;
  double photons = 2000;      ///< nominal, before the dose control
  bool variations = true;     ///< draw coil pattern, material, scatter, MTF (else the default simulator's)
  int mirroredEvery = 10;     ///< every n-th view is stored mirrored (0: none); it must be reported, not posed
  int maxDistractorBeads = 4; ///< each view draws 0..this many distractor beads
  /// ...and, with the variations, 0..this many needles, ECG electrodes or stent wires
  /// (Simulation/Distractors.h, in ImagingVariations::distractors).
  int maxOtherDistractors = 3;
  int threads = 0;
};

/// One view's drawn parameters.
struct PoseRobustnessCase {
  int layout = 0, view = 0;
  double primaryDeg = 0, secondaryDeg = 0, sid = 1000, sod = 600, fgDepth = 170;
  Vec2 principalOffsetPx{0, 0};
  int detector = 0; ///< 0: 1017^2 at 0.29 mm; 1: 1240 x 960 at 0.2 mm
  double sphereDiameter = 4;
  bool mirrored = false;
  /// Distractors: metal beads of 1-6 mm (the spheres' material) in the patient, 60-150 mm
  /// above the frame and within 60 mm of its axis, rendered but not in the frame file.
  int distractorBeads = 0;
  ImagingVariations variations;
  std::uint64_t seed = 1;  ///< noise
  std::string key() const; ///< "L<layout>V<view>s<seed>": the row's identity for resuming
};

struct PoseRobustnessRow {
  std::string key;
  PoseRobustnessCase c;
  std::string status; ///< ok | flagged | refused | mirrored | failed (an error other than a refusal)
  std::string reason; ///< the refusal or error
  int inView = 0;     ///< spheres whose blob is wholly inside the image and touches no other (truth)
  int detected = 0, matched = 0, correct = 0, wrong = 0;
  double rotationErrorDeg = -1, translationErrorMm = -1; ///< -1: no pose
  double seconds = 0;                                    ///< detect + match + DLT + PnP
  FiducialMatchReport report; ///< the estimator's account of the view (expected under its pose, rejections)
};

/// The study's design: views drawn from the ranges (LAO/RAO and CRA/CAU +-30 deg,
/// SID 900-1250 mm, SOD 0.55-0.65 SID, the FG 140-180 mm below the isocentre, principal
/// point up to 50 px off, both detectors, sphere diameter 2-6 mm per layout).
std::vector<PoseRobustnessCase> poseRobustnessDesign(const PoseRobustnessOptions& options);

/// The layout of case.layout (a random layout that passes checkFrameLayout; plates from `like`).
FrameDefinition poseRobustnessLayout(const PoseRobustnessOptions& options, int layout, double sphereDiameter,
                                     const FrameDefinition& like);

/// Render, estimate, score one case. `patient`: the CT (HU) or an air volume.
PoseRobustnessRow runPoseRobustnessCase(const PoseRobustnessCase& c, const FrameDefinition& layout,
                                        const VolumeF& patient, const PoseRobustnessOptions& options);

/// CSV line format of the rows (header and one line; the reader takes back the key only).
std::string poseRobustnessCsvHeader();
std::string poseRobustnessCsvLine(const PoseRobustnessRow& row);

} // namespace mtfn

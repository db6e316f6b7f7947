#pragma once
// One case registered by one of the paper's three methods (Docs/Algorithms.md §12), from plain
// values: what `mtfn register`, the experiments and the benchmark share.
//   Ours      C-arm pose by PnP on the frame's fiducials (estimateCArmPose), composed with
//             the initial T_Patient^FG; the frame masked out; CMA-ES then BOBYQA. When the
//             pose fails: the naive start, status "fallback_naive", flag "pose_failed".
//   Naive     the nominal pose from the C-arm angles (AP when absent) and SOD with the CT
//             centre at the isocentre, then the intensity registration with a wider search.
//   PoseOnly  the PnP pose composed with a fixed correction T_Patient^FG, no intensity step.
#include "Case/CaseData.h"
#include "Case/RegistrationMethod.h"
#include "Case/RegistrationStatus.h"
#include "Core/RunControl.h"
#include "DRR/LevelVolumes.h"
#include "Pose/CArmPoseEstimator.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/FrameMask.h"

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// The image side of a case (the CT is passed apart: it is large and shared between cases).
struct CaseImage {
  cv::Mat fluoroLineIntegral; ///< CV_32F, the carm's size, line-integral domain
  CArmSpec carm;
  FrameDefinition frame;
  Mat4 initPatientToFG = Mat4::Identity(); ///< init.json: T_Patient^FG
};

struct CaseRegistrationOptions {
  RegistrationMethod method = RegistrationMethod::Ours;
  std::optional<Mat4> correctionPatientToFG; ///< PoseOnly: the fixed T_Patient^FG
  /// A known C-arm pose T_FG^Source instead of PnP (evaluating the intensity step alone).
  std::optional<Mat4> givenFGToSource;
  CArmPoseOptions pose;
  bool maskFrame = true; ///< leave the frame (FrameMask) out of the similarity
  /// All parts: unmasked, the plates' side faces pull oblique views (Docs/Registration.md,
  /// "Why the defaults").
  FrameMaskOptions mask;
  /// Stage options for Ours; Naive widens the CMA-ES search (naiveSigma, ...) and never
  /// runs stage 0 (the paper's baseline).
  FluoroCTRegistrationOptions intensity;
  Vec6 naiveSigma = (Vec6() << 8 * M_PI / 180, 8 * M_PI / 180, 8 * M_PI / 180, 20, 20, 30).finished();
  int naivePopulation = 20;
  long naiveMaxEvaluations = 3000;
  /// Quality report: a final fine-level PGNCC cost above suspectCost, or a PnP reprojection
  /// RMS above suspectRmsPx, sets the flag "registration_suspect". Empty suspectCost: by the
  /// fine stage's weighting, signal-weighted (the default) 0.35, uniform 0.95: between where
  /// the simulated successes and the wrong-vertebra failures end (Docs/Registration.md, the
  /// quality report). An absolute level, so it depends on the images (noise, blur, what is
  /// masked, the patch size): recalibrate on real ones.
  std::optional<double> suspectCost;
  double suspectRmsPx = 2.0;
};

struct CaseRegistrationReport {
  RegistrationResult result;                           ///< what result.json holds
  std::optional<FluoroCTRegistrationResult> intensity; ///< absent for PoseOnly
  std::optional<CArmPoseEstimate> pose;                ///< absent for Naive, a given pose or a failed PnP
  std::vector<std::string> notes;                      ///< human-readable, for the log
};

/// The cost above which a result is suspect: options.suspectCost, else by the fine weighting.
double suspectCostThreshold(const CaseRegistrationOptions& options);

/// Source-isocentre distance used to size the level volumes: carm.sod, else 0.6 SID.
double nominalSod(const CArmSpec& carm);

/// The level volumes a registration with `options` needs, for this C-arm.
LevelVolumes prepareLevelVolumes(const VolumeF& ctHU, const CArmSpec& carm, const FluoroCTRegistrationOptions& options,
                                 int threads = 0);

/// The nominal T_Patient^Source of the naive method; adds a note when angles or sod are assumed.
Mat4 nominalPatientToSource(const CArmSpec& carm, const Vec3& ctCentre, std::vector<std::string>* notes = nullptr);

/// The pose-only method's fixed correction T_Patient^FG = (T_FG^Source)^-1 T_Patient^Source
/// from the "ours" result of a reference image. InputError when the result lacks either
/// pose or fell back to the naive start (its FGToSource would not be PnP's), or has a status
/// that is not a result (failed, cancelled, or not a status name).
Mat4 correctionFromResult(const RegistrationResult& ours);

/// Register one case. `volumes` must come from prepareLevelVolumes for this carm (or any
/// LevelVolumes holding the stage levels); it may be null for PoseOnly, which needs no CT.
/// `ctCentre` is the CT's physical centre (LPS mm).
/// Throws InputError for bad input (PoseOnly without a correction included). When PoseOnly's
/// PnP fails the result has status "failed", flag "pose_failed" and no PatientToSource.
/// `control`: progress (stages "pose", then those of registerFluoroToCT) and cancellation; a
/// cancelled call returns status "cancelled" (RegistrationStatus::Cancelled) and no
/// PatientToSource, similarity cost or evaluations.
CaseRegistrationReport registerCase(const CaseImage& image, const LevelVolumes* volumes, const Vec3& ctCentre,
                                    const CaseRegistrationOptions& options = {}, const RunControl& control = {});

} // namespace mtfn

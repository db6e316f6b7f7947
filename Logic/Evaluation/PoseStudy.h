#pragma once
// The paper's C-arm pose experiments on simulated views: the pose error against the number
// of fiducials used (Fig. 7B) and the virtual augmentation error of 2D navigation
// (Table II). Views are rendered in memory (simulateFluoro) from a patient CT and the
// mounting frame, the pose is estimated as in `mtfn pose` (estimateCArmPose), and the
// errors are gathered as running statistics; the caller prints them (mtfn experiment
// fiducial-count | roadmap; results recorded in Docs/Experiments-Pose.md). Deterministic
// for a seed. Frames and units: mm, degrees, px; FG = the field generator's frame, Source
// = the C-arm camera, MT = the tracker.
#include "Case/CaseData.h"
#include "Geometry/CArmCamera.h"
#include "Simulation/CaseScenario.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace mtfn {

/// Mean and sample standard deviation (n - 1) of a series, accumulated one value at a time.
struct RunningStats {
  double sum = 0, sq = 0;
  int n = 0;
  void add(double x) {
    sum += x;
    sq += x * x;
    ++n;
  }
  double mean() const { return n ? sum / n : 0; } ///< 0 for an empty series
  double sd() const {
    return n > 1 ? std::sqrt(std::max(0.0, (sq - sum * sum / n) / (n - 1))) : 0;
  } ///< 0 below 2 values
};

struct PoseStudyOptions {
  double photons = 2000; ///< expected counts per pixel without attenuation
  /// The patient CT is in the image. False: the patient is air (muAir = 0): the image holds
  /// what the decomposition's residual would, the frame's parts with their quantum noise.
  bool anatomy = false;
  std::uint64_t seed = 1;
  int trials = 20; ///< fiducial subsets per group and view, or needle poses per image
  int images = 5;  ///< roadmap: images (noise realisations) per view
};

/// One simulated view of the paper's C-arm (1017^2 px of 0.29 mm) and its true poses.
struct PoseView {
  CArmCamera camera;
  CasePoses poses;
  cv::Mat lineIntegral; ///< CV_32F
};

/// Render the view at (primary, secondary) deg and SID (mm) with the noise seed `seed`.
PoseView simulatePoseView(double primaryDeg, double secondaryDeg, double sid, const VolumeF& patient,
                          const FrameDefinition& frame, const PoseStudyOptions& options, std::uint64_t seed);

/// A group of Fig. 7B: subsets of lo..hi fiducials (drawn uniformly), from both layers or,
/// `flat`, from one layer only (drawn per subset), and the pose errors of their PnP poses.
struct FiducialCountGroup {
  std::string name;
  int lo = 0, hi = 0;
  bool flat = false;
  RunningStats rotationDeg;    ///< rotation angle of T_est T_true^-1
  RunningStats translationMm;  ///< displacement of the point (0, 0, 20) mm of FG
  RunningStats reprojectionPx; ///< RMS over every matched fiducial, with the subset's pose
  RunningStats failures;       ///< subsets PnP refused (n counts them)
};

/// The paper's groups: 19-17, 16-14, 13-11, 10-8, 7-6, 5, 4, 5-flat, 4-flat.
std::vector<FiducialCountGroup> fiducialCountGroups();

/// One view's subsets: for each group, `trials` subsets of the matched fiducials `ids` with
/// their detected centres `uv`, each posed by PnP and compared with the true T_FG^Source.
/// Groups larger than the matched (or one layer's) fiducials are skipped.
void addFiducialSubsetTrials(const std::vector<int>& ids, const std::vector<Vec2>& uv, const FrameDefinition& frame,
                             const CArmCamera& camera, const Mat4& trueFGToSource, int trials, std::mt19937_64& rng,
                             std::vector<FiducialCountGroup>& groups);

struct FiducialCountStudy {
  int views = 0; ///< views with a pose (LAO/RAO -30..30 step 10 x CRA/CAU -10, 0, 10)
  std::vector<FiducialCountGroup> groups;
};

/// Fig. 7B: 21 views; a view whose pose is refused is logged and left out.
FiducialCountStudy runFiducialCountStudy(const VolumeF& patient, const FrameDefinition& frame,
                                         const PoseStudyOptions& options,
                                         const std::function<void(const std::string&)>& log = {});

/// Table II for one view, for the two projections of the same needle poses: [0] the DLT's P
/// (the paper's 2D navigation), [1] K [R|t] of the PnP pose with the nominal K (the 3D
/// navigation's pose). Tracker noise 0.1 mm per axis; the needle's tip 40-140 mm above the
/// frame within +-40 mm, a point 50 mm up its shaft.
struct RoadmapViewStudy {
  std::string name;
  int refused = 0;        ///< images that gave no pose
  int noDlt = 0;          ///< images with a pose but no DLT (PnP row only)
  RunningStats fiducials; ///< matched fiducials per image
  RunningStats tipDistanceMm[2], signedXMm[2], signedYMm[2], angleDeg[2];
};

/// Table II: the views AP, LAO10/CRA1 and RAO10/CAU1, `images` images each.
std::vector<RoadmapViewStudy> runRoadmapStudy(const VolumeF& patient, const FrameDefinition& frame,
                                              const PoseStudyOptions& options,
                                              const std::function<void(const std::string&)>& log = {});

} // namespace mtfn

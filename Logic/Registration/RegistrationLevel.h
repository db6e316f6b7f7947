#pragma once
// One level of the registration: the fixed image block-averaged to the level, its PGNCC
// metric (patch radius and weighting of the stage), the level's camera and attenuation
// volume, and the mask. What a stage evaluates its cost on: the DRR of a pose T_Patient^Source
// at the level, scored against the fixed image (lower = more similar).
#include "DRR/LevelVolumes.h"
#include "DRR/RayCaster.h"
#include "Geometry/RigidTransform.h"
#include "Similarity/ImageSimilarity.h"

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <vector>

namespace mtfn {

/// Runs two tasks at once and returns when both are done (Navigation/TaskPairRunner.h).
using TaskPair = std::function<void(const std::function<void()>&, const std::function<void()>&)>;

class RegistrationLevel {
public:
  /// `fixedFull`: the full-resolution fixed image (line-integral domain); `maskFull`: optional
  /// CV_8UC1 full-resolution mask (!= 0 = used), empty for none; `metricThreads`: threads of
  /// one similarity evaluation (1 where whole DRRs run in parallel). Throws InputError when
  /// the fixed image at the level does not fit the level's camera, the mask is not CV_8UC1,
  /// or the level is not prepared in `volumes`.
  /// `castPair`, when set: cost() casts the DRR's upper and lower halves as its two tasks
  /// (each single-threaded), instead of with castThreads.
  RegistrationLevel(const cv::Mat& fixedFull, const LevelVolumes& volumes, int level, int patchRadius,
                    PatchGradNccOptions::PatchWeighting weighting, const cv::Mat& maskFull, int metricThreads,
                    TaskPair castPair = {});

  int level() const { return k_; }
  const CArmCamera& camera() const { return camera_; }

  /// The cost of one pose, its DRR cast with `castThreads` into `drr` (reused between calls).
  double cost(const Mat4& patientToSource, cv::Mat& drr, int castThreads) const;
  /// The costs of many poses, one pose per thread at a time (each DRR single-threaded: at
  /// the coarse level a DRR is too small to split). values[i] belongs to poses[i].
  void costs(const std::vector<Mat4>& poses, int threads, Eigen::VectorXd& values) const;

private:
  int k_ = 1;
  CArmCamera camera_;
  const AttenuationVolume* volume_ = nullptr;
  RayCastOptions cast_;
  std::unique_ptr<PatchGradNcc> metric_;
  TaskPair pair_;
  struct Half {
    CArmCamera camera; ///< the level camera's rows [begin, end)
    RayCastOptions cast;
    int begin = 0, end = 0;
  };
  Half halves_[2];
};

} // namespace mtfn

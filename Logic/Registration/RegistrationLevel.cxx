#include "Registration/RegistrationLevel.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Registration/FluoroCTRegistration.h"

#include <opencv2/imgproc.hpp>

#include <string>

namespace mtfn {

RegistrationLevel::RegistrationLevel(const cv::Mat& fixedFull, const LevelVolumes& volumes, int level, int radius,
                                     PatchGradNccOptions::PatchWeighting weighting, const cv::Mat& maskFull,
                                     int metricThreads, TaskPair castPair)
    : pair_(std::move(castPair)) {
  k_ = level;
  camera_ = volumes.camera(level);
  volume_ = &volumes.volume(level);
  cast_ = volumes.castOptions(level, 1);
  const cv::Mat fixed = fixedImageAtLevel(fixedFull, level);
  if (fixed.cols != camera_.width() || fixed.rows != camera_.height())
    throw InputError("registration: the level-" + std::to_string(level) + " fixed image is " +
                     std::to_string(fixed.cols) + "x" + std::to_string(fixed.rows) + ", the camera's " +
                     std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
  PatchGradNccOptions po;
  po.patchRadius = radius;
  po.weighting = weighting;
  po.threads = metricThreads;
  const cv::Mat used = maskAtLevel(maskFull, level);
  if (!used.empty()) {
    // The DRR is traced only where used (zero elsewhere); the similarity takes the used
    // region less the 3 px its gradients reach (5x5 smoothing + 3x3 Sobel), so neither
    // the masked content of the fixed image nor the DRR's zeros enter any gradient.
    cast_.mask = used;
    cv::erode(used, po.mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)), cv::Point(-1, -1), 1,
              cv::BORDER_CONSTANT, cv::Scalar(255));
  }
  metric_ = std::make_unique<PatchGradNcc>(fixed, po);
  if (pair_) {
    // Two windows of the level camera (the principal point moved with the rows): the same
    // rays as the whole image's, so the halves make up its DRR.
    const int h = camera_.height(), split = h / 2;
    const int rows[3] = {0, split, h};
    for (int k = 0; k < 2; ++k) {
      Half& half = halves_[k];
      half.begin = rows[k];
      half.end = rows[k + 1];
      half.camera = CArmCamera(camera_.width(), half.end - half.begin, camera_.sid(), camera_.pixelSpacing(),
                               camera_.principalPoint() - Vec2(0, half.begin));
      half.cast = cast_;
      half.cast.threads = 1;
      if (!cast_.mask.empty()) half.cast.mask = cast_.mask.rowRange(half.begin, half.end).clone();
    }
  }
}

double RegistrationLevel::cost(const Mat4& pose, cv::Mat& drr, int castThreads) const {
  if (pair_) {
    drr.create(camera_.height(), camera_.width(), CV_32F);
    cv::Mat upper = drr.rowRange(halves_[0].begin, halves_[0].end),
            lower = drr.rowRange(halves_[1].begin, halves_[1].end); // castDrr writes into these rows
    pair_([&] { castDrr(*volume_, halves_[0].camera, pose, halves_[0].cast, upper); },
          [&] { castDrr(*volume_, halves_[1].camera, pose, halves_[1].cast, lower); });
    return metric_->cost(drr);
  }
  RayCastOptions o = cast_;
  o.threads = castThreads;
  castDrr(*volume_, camera_, pose, o, drr);
  return metric_->cost(drr);
}

void RegistrationLevel::costs(const std::vector<Mat4>& poses, int threads, Eigen::VectorXd& values) const {
  values.resize(Eigen::Index(poses.size()));
  parallelFor(
      long(poses.size()), threads,
      [&](long begin, long end) {
        cv::Mat drr;
        for (long i = begin; i < end; ++i) values[i] = cost(poses[std::size_t(i)], drr, 1);
      },
      1);
}

} // namespace mtfn

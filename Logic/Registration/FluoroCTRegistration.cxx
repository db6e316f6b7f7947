#include "Registration/FluoroCTRegistration.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "DRR/RayCaster.h"
#include "Optimization/Bobyqa.h"
#include "Optimization/CmaEs.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace mtfn {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

int threadCount(int requested) { return requested > 0 ? requested : defaultThreadCount(); }

/// One level: the fixed image, its metric, the camera and the volume.
struct Level {
  int k = 1;
  CArmCamera camera;
  const AttenuationVolume* volume = nullptr;
  RayCastOptions cast;
  std::unique_ptr<PatchGradNcc> metric;

  Level(const cv::Mat& fixedFull, const LevelVolumes& volumes, int level, int radius,
        PatchGradNccOptions::PatchWeighting weighting, const cv::Mat& maskFull, int metricThreads) {
    k = level;
    camera = volumes.camera(level);
    volume = &volumes.volume(level);
    cast = volumes.castOptions(level, 1);
    const cv::Mat fixed = fixedImageAtLevel(fixedFull, level);
    if (fixed.cols != camera.width() || fixed.rows != camera.height())
      throw InputError("registration: the level-" + std::to_string(level) + " fixed image is " +
                       std::to_string(fixed.cols) + "x" + std::to_string(fixed.rows) + ", the camera's " +
                       std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
    PatchGradNccOptions po;
    po.patchRadius = radius;
    po.weighting = weighting;
    po.threads = metricThreads;
    const cv::Mat used = maskAtLevel(maskFull, level);
    if (!used.empty()) {
      // The DRR is traced only where used (zero elsewhere); the similarity takes the used
      // region less the 3 px its gradients reach (5x5 smoothing + 3x3 Sobel), so neither
      // the masked content of the fixed image nor the DRR's zeros enter any gradient.
      cast.mask = used;
      cv::erode(used, po.mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)), cv::Point(-1, -1), 1,
                cv::BORDER_CONSTANT, cv::Scalar(255));
    }
    metric = std::make_unique<PatchGradNcc>(fixed, po);
  }

  double cost(const Mat4& pose, cv::Mat& drr, int castThreads) const {
    RayCastOptions o = cast;
    o.threads = castThreads;
    castDrr(*volume, camera, pose, o, drr);
    return metric->cost(drr);
  }
};

/// Costs of many poses at one level, one pose per thread at a time (each DRR single-threaded:
/// at level 8 a DRR is too small to split).
void costsInParallel(const Level& L, const std::vector<Mat4>& poses, int threads, Eigen::VectorXd& values) {
  values.resize(Eigen::Index(poses.size()));
  parallelFor(long(poses.size()), threads, [&](long begin, long end) {
    cv::Mat drr;
    for (long i = begin; i < end; ++i) values[i] = L.cost(poses[std::size_t(i)], drr, 1);
  }, 1);
}

} // namespace

double registrationCostAt(const cv::Mat& fixedFull, const LevelVolumes& volumes, const Mat4& pose,
                          RegistrationStage stage, const FluoroCTRegistrationOptions& o) {
  const std::string why = rigidTransformProblem(pose, 1e-6);
  if (!why.empty()) throw InputError("registration: the pose is not rigid: " + why);
  const int threads = threadCount(o.threads);
  const bool fine = stage == RegistrationStage::Fine;
  const Level L(fixedFull, volumes, fine ? o.fineLevel : o.coarseLevel, fine ? o.fineRadius : o.coarseRadius,
                fine ? o.fineWeighting : o.coarseWeighting, o.mask, threads);
  cv::Mat drr;
  return L.cost(pose, drr, threads);
}

FluoroCTRegistrationResult registerFluoroToCT(const cv::Mat& fixedFull, const LevelVolumes& volumes,
                                              const Vec3& centrePatient, const Mat4& initial,
                                              const FluoroCTRegistrationOptions& o) {
  const auto t0 = Clock::now();
  const std::string why = rigidTransformProblem(initial, 1e-6);
  if (!why.empty()) throw InputError("registration: the initial pose is not rigid: " + why);
  const CArmCamera full = volumes.camera(1);
  if (fixedFull.cols != full.width() || fixedFull.rows != full.height())
    throw InputError("registration: the fixed image is " + std::to_string(fixedFull.cols) + "x" +
                     std::to_string(fixedFull.rows) + ", the camera " + std::to_string(full.width()) + "x" +
                     std::to_string(full.height()));
  if (o.populationSize < 2) throw InputError("registration: populationSize must be >= 2");
  const bool search = (o.searchHalfWidthMm.array() > 0).any();
  if (!o.searchHalfWidthMm.allFinite() || (o.searchHalfWidthMm.array() < 0).any())
    throw InputError("registration: searchHalfWidthMm must be finite and >= 0 (mm)");
  if (search) {
    if (!(o.searchStepMm > 0) || !std::isfinite(o.searchStepMm))
      throw InputError("registration: searchStepMm must be > 0 (mm)");
    if (o.searchStarts < 1) throw InputError("registration: searchStarts must be >= 1");
    const double points = (2 * std::floor(o.searchHalfWidthMm.x() / o.searchStepMm) + 1) *
                          (2 * std::floor(o.searchHalfWidthMm.y() / o.searchStepMm) + 1);
    if (points > 10000)
      throw InputError("registration: the translation grid would have " + std::to_string(long(points)) +
                       " points (at most 10000): widen searchStepMm or narrow searchHalfWidthMm");
  }
  const int threads = threadCount(o.threads);

  FluoroCTRegistrationResult res;
  res.patientToSource = initial;
  res.mask = o.mask;

  // Stage 1: CMA-ES, the lambda candidates of a generation in parallel.
  {
    const auto t1 = Clock::now();
    const Level L(fixedFull, volumes, o.coarseLevel, o.coarseRadius, o.coarseWeighting, o.mask, 1);
    cv::Mat drr;
    res.initialCost = L.cost(initial, drr, threads);
    double maxv = 0;
    cv::minMaxLoc(drr, nullptr, &maxv);
    if (!(maxv > 0))
      throw InputError("registration: the CT does not overlap the view at the initial pose (the DRR is zero "
                       "everywhere); check the CT and the initial pose");
    res.coarseCost = res.initialCost;
    // Where CMA-ES starts: the initial pose, or stage 0's best local minima (with their costs).
    std::vector<std::pair<Mat4, double>> starts{{res.patientToSource, res.initialCost}};
    if (o.runCoarse && search) {
      // Stage 0: the coarse cost over a grid of in-plane translations (Source x, y at the CT
      // centre). Its best few local minima, at least searchMinSeparationMm apart, each start a
      // CMA-ES (the best alone was measured to be a neighbouring vertebra at times: a rotated
      // start can misalign the right one).
      const PoseParameterization grid(res.patientToSource, centrePatient, PoseParameterKind::RotationVector);
      const int nx = int(std::floor(o.searchHalfWidthMm.x() / o.searchStepMm));
      const int ny = int(std::floor(o.searchHalfWidthMm.y() / o.searchStepMm));
      const int w = 2 * nx + 1;
      std::vector<Mat4> poses;
      for (int j = -ny; j <= ny; ++j)
        for (int i = -nx; i <= nx; ++i) {
          Vec6 d = Vec6::Zero();
          d[3] = i * o.searchStepMm;
          d[4] = j * o.searchStepMm;
          poses.push_back(grid.patientToSource(d));
        }
      Eigen::VectorXd costs;
      costsInParallel(L, poses, threads, costs);
      res.searchEvaluations = long(poses.size());
      std::vector<int> order(poses.size()); // grid points, cheapest first
      for (size_t k = 0; k < order.size(); ++k) order[k] = int(k);
      std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return costs[x] < costs[y]; });
      std::vector<int> chosen; // greedy: the cheapest not within the separation of a chosen one
      const double sep = o.searchMinSeparationMm / o.searchStepMm;
      for (int k : order) {
        if (int(chosen.size()) == o.searchStarts) break;
        bool apart = true;
        for (int c : chosen) apart = apart && std::hypot(k % w - c % w, k / w - c / w) >= sep;
        if (apart) chosen.push_back(k);
      }
      starts.clear();
      for (int k : chosen) starts.emplace_back(poses[std::size_t(k)], costs[k]);
    }
    if (o.runCoarse) {
      long evals = res.searchEvaluations;
      res.coarseStop = "no start improved on the initial pose";
      for (size_t k = 0; k < starts.size(); ++k) {
        const PoseParameterization param(starts[k].first, centrePatient, o.parameters, o.coarseSigma);
        CmaEsOptions co;
        co.populationSize = o.populationSize;
        co.seed = o.seed + k;
        co.maxEvaluations = o.coarseMaxEvaluations;
        co.lowerBounds = Eigen::VectorXd::Constant(6, -o.boxSigmas);
        co.upperBounds = Eigen::VectorXd::Constant(6, o.boxSigmas);
        co.tolX = o.coarseTolX; // in sigma units
        co.tolFun = o.coarseTolFun;
        const BatchObjective objective = [&](const Eigen::MatrixXd& X, Eigen::VectorXd& values) {
          std::vector<Mat4> ps;
          for (int i = 0; i < X.cols(); ++i) ps.push_back(param.patientToSourceScaled(X.col(i)));
          costsInParallel(L, ps, threads, values);
        };
        const CmaEsResult cr = minimizeCmaEs(objective, Eigen::VectorXd::Zero(6), Eigen::VectorXd::Ones(6), co);
        // The distribution mean is the solution (xreg); the best sample, or the start itself,
        // when that is cheaper.
        Mat4 pose = param.patientToSourceScaled(cr.x);
        double c = L.cost(pose, drr, threads);
        evals += cr.evaluations + 1;
        std::string stop = cr.stopReason;
        if (cr.bestF < c) {
          pose = param.patientToSourceScaled(cr.bestX);
          c = cr.bestF;
        }
        if (starts[k].second < c) {
          pose = starts[k].first;
          c = starts[k].second;
          stop += " (its start kept)";
        }
        if (c <= res.coarseCost) { // never worse than the initial pose; the cheapest start's result wins
          res.patientToSource = pose;
          res.coarseCost = c;
          res.coarseStop = starts.size() > 1 ? "start " + std::to_string(k + 1) + " of " +
                                                   std::to_string(starts.size()) + ": " + stop
                                             : stop;
        }
      }
      res.coarseEvaluations = evals;
    }
    res.coarseSeconds = since(t1);
  }
  res.cost = res.coarseCost;
  res.coarsePatientToSource = res.patientToSource;

  // Stage 2: BOBYQA at the fine level, the frame recomputed at the coarse result.
  if (o.runFine) {
    const auto t2 = Clock::now();
    const Level L(fixedFull, volumes, o.fineLevel, o.fineRadius, o.fineWeighting, o.mask, threads);
    const PoseParameterization param(res.patientToSource, centrePatient, o.parameters, o.fineHalfWidth);
    cv::Mat drr;
    BobyqaOptions bo;
    bo.lowerBounds = Eigen::VectorXd::Constant(6, -1);
    bo.upperBounds = Eigen::VectorXd::Constant(6, 1);
    bo.initialStep = Eigen::VectorXd::Constant(6, 0.25);
    bo.maxEvaluations = o.fineMaxEvaluations;
    bo.xtolRel = o.fineXtolRel;
    bo.ftolRel = 1e-6;
    bool haveStart = false; // NLopt evaluates the start first; keep that value for 12.c
    const BobyqaResult br = minimizeBobyqa(
        [&](const Eigen::VectorXd& u) {
          const double c = L.cost(param.patientToSourceScaled(u), drr, threads);
          if (!haveStart && u.isZero(0)) {
            res.fineStartCost = c;
            haveStart = true;
          }
          return c;
        },
        Eigen::VectorXd::Zero(6), bo);
    if (!haveStart) res.fineStartCost = L.cost(res.patientToSource, drr, threads);
    res.patientToSource = param.patientToSourceScaled(br.x);
    res.cost = br.f;
    res.fineEvaluations = br.evaluations;
    res.fineStop = br.codeName;
    res.fineSeconds = since(t2);
  }
  res.totalSeconds = since(t0);
  return res;
}

} // namespace mtfn

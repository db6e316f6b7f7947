#include "Registration/RegistrationStages.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Optimization/Bobyqa.h"
#include "Optimization/CmaEs.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mtfn {
namespace {

int threadCount(int requested) { return requested > 0 ? requested : defaultThreadCount(); }

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// Keeps a stage's reports monotone: the fraction never goes back, the best cost never up.
struct StageReporter {
  const RunControl& control;
  std::string_view stage;
  double fraction = 0, best = nan;
  void operator()(long evaluations, double cost, double f) {
    if (!control.progress) return;
    if (!std::isnan(cost) && (std::isnan(best) || cost < best)) best = cost;
    fraction = std::max(fraction, std::min(1.0, std::max(0.0, f)));
    control.report({stage, evaluations, best, fraction});
  }
};

} // namespace

// ---- Stage 0 ----

TranslationSearchOptions translationSearchOptions(const FluoroCTRegistrationOptions& o) {
  TranslationSearchOptions s;
  s.halfWidthMm = o.searchHalfWidthMm;
  s.stepMm = o.searchStepMm;
  s.minSeparationMm = o.searchMinSeparationMm;
  s.starts = o.searchStarts;
  s.threads = o.threads;
  return s;
}

void checkTranslationSearchOptions(const TranslationSearchOptions& o) {
  if (!o.halfWidthMm.allFinite() || (o.halfWidthMm.array() < 0).any())
    throw InputError("registration: searchHalfWidthMm must be finite and >= 0 (mm)");
  if (!(o.stepMm > 0) || !std::isfinite(o.stepMm)) throw InputError("registration: searchStepMm must be > 0 (mm)");
  if (o.starts < 1) throw InputError("registration: searchStarts must be >= 1");
  const double points =
      (2 * std::floor(o.halfWidthMm.x() / o.stepMm) + 1) * (2 * std::floor(o.halfWidthMm.y() / o.stepMm) + 1);
  if (points > 10000)
    throw InputError("registration: the translation grid would have " + std::to_string(long(points)) +
                     " points (at most 10000): widen searchStepMm or narrow searchHalfWidthMm");
}

TranslationSearchResult runTranslationSearchStage(const RegistrationLevel& L, const Vec3& centrePatient,
                                                  const Mat4& start, const TranslationSearchOptions& o,
                                                  const RunControl& control) {
  checkTranslationSearchOptions(o);
  const int threads = threadCount(o.threads);
  TranslationSearchResult res;
  StageReporter report{control, stage_names::translationSearch};
  report(0, nan, 0);
  // Source x, y at the CT centre, no rotation. Its best few local minima, at least
  // minSeparationMm apart, each start a CMA-ES (the best alone was measured to be a
  // neighbouring vertebra at times: a rotated start can misalign the right one).
  const PoseParameterization grid(start, centrePatient, PoseParameterKind::RotationVector);
  const int nx = int(std::floor(o.halfWidthMm.x() / o.stepMm));
  const int ny = int(std::floor(o.halfWidthMm.y() / o.stepMm));
  const int w = 2 * nx + 1;
  std::vector<Mat4> poses;
  for (int j = -ny; j <= ny; ++j)
    for (int i = -nx; i <= nx; ++i) {
      Vec6 d = Vec6::Zero();
      d[3] = i * o.stepMm;
      d[4] = j * o.stepMm;
      poses.push_back(grid.patientToSource(d));
    }
  // In batches, so the token is polled and progress reported while the grid is evaluated
  // (each pose's cost does not depend on the batching).
  const std::size_t batch = 16;
  Eigen::VectorXd costs(Eigen::Index(poses.size())), part;
  for (std::size_t b = 0; b < poses.size(); b += batch) {
    if (control.cancelled()) {
      res.cancelled = true;
      return res;
    }
    const std::size_t e = std::min(poses.size(), b + batch);
    L.costs(std::vector<Mat4>(poses.begin() + long(b), poses.begin() + long(e)), threads, part);
    costs.segment(Eigen::Index(b), Eigen::Index(e - b)) = part;
    res.evaluations = long(e);
    report(res.evaluations, part.minCoeff(), double(e) / double(poses.size()));
  }
  std::vector<int> order(poses.size()); // grid points, cheapest first
  for (size_t k = 0; k < order.size(); ++k) order[k] = int(k);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return costs[x] < costs[y]; });
  std::vector<int> chosen; // greedy: the cheapest not within the separation of a chosen one
  const double sep = o.minSeparationMm / o.stepMm;
  for (int k : order) {
    if (int(chosen.size()) == o.starts) break;
    bool apart = true;
    for (int c : chosen) apart = apart && std::hypot(k % w - c % w, k / w - c / w) >= sep;
    if (apart) chosen.push_back(k);
  }
  for (int k : chosen) res.starts.push_back({poses[std::size_t(k)], costs[k]});
  return res;
}

// ---- Stage 1 ----

CoarseStageOptions coarseStageOptions(const FluoroCTRegistrationOptions& o) {
  CoarseStageOptions c;
  c.parameters = o.parameters;
  c.sigma = o.coarseSigma;
  c.boxSigmas = o.boxSigmas;
  c.populationSize = o.populationSize;
  c.maxEvaluations = o.coarseMaxEvaluations;
  c.tolX = o.coarseTolX;
  c.tolFun = o.coarseTolFun;
  c.seed = o.seed;
  c.threads = o.threads;
  return c;
}

CoarseStageResult runCoarseStage(const RegistrationLevel& L, const Vec3& centrePatient,
                                 const std::vector<StartPose>& starts, const CoarseStageOptions& o,
                                 const RunControl& control) {
  if (o.populationSize < 2) throw InputError("registration: populationSize must be >= 2");
  const int threads = threadCount(o.threads);
  CoarseStageResult res;
  StageReporter report{control, stage_names::coarse};
  report(0, nan, 0);
  cv::Mat drr;
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < starts.size(); ++k) {
    if (control.cancelled()) {
      res.cancelled = true;
      return res;
    }
    const PoseParameterization param(starts[k].patientToSource, centrePatient, o.parameters, o.sigma);
    CmaEsOptions co;
    co.populationSize = o.populationSize;
    co.seed = o.seed + k;
    co.maxEvaluations = o.maxEvaluations;
    co.lowerBounds = Eigen::VectorXd::Constant(6, -o.boxSigmas);
    co.upperBounds = Eigen::VectorXd::Constant(6, o.boxSigmas);
    co.tolX = o.tolX; // in sigma units
    co.tolFun = o.tolFun;
    // Progress within a start: the larger of the budget used and how far the spread has
    // shrunk towards tolX (from 1 sigma; on a log scale): CMA-ES usually stops on tolX long
    // before its budget.
    const double before = double(k) / double(starts.size());
    const long evaluationsBefore = res.evaluations;
    co.onGeneration = [&](const CmaEsGeneration& g) {
      if (control.progress) {
        double f = o.maxEvaluations > 0 ? double(g.evaluations) / double(o.maxEvaluations) : 0;
        if (o.tolX > 0 && o.tolX < 1 && g.maxStdDev > 0)
          f = std::max(f, std::log(1 / g.maxStdDev) / std::log(1 / o.tolX));
        report(evaluationsBefore + g.evaluations, g.bestF, before + std::min(f, 1.0) / double(starts.size()));
      }
      return !control.cancelled();
    };
    const BatchObjective objective = [&](const Eigen::MatrixXd& X, Eigen::VectorXd& values) {
      std::vector<Mat4> ps;
      for (int i = 0; i < X.cols(); ++i) ps.push_back(param.patientToSourceScaled(X.col(i)));
      L.costs(ps, threads, values);
    };
    const CmaEsResult cr = minimizeCmaEs(objective, Eigen::VectorXd::Zero(6), Eigen::VectorXd::Ones(6), co);
    if (cr.stopReason == "stopped") { // cancelled: the mean is no result
      res.evaluations += cr.evaluations;
      res.cancelled = true;
      return res;
    }
    // The distribution mean is the solution (xreg); the best sample, or the start itself,
    // when that is cheaper.
    Mat4 pose = param.patientToSourceScaled(cr.x);
    double c = L.cost(pose, drr, threads);
    res.evaluations += cr.evaluations + 1;
    std::string stop = cr.stopReason;
    if (cr.bestF < c) {
      pose = param.patientToSourceScaled(cr.bestX);
      c = cr.bestF;
    }
    if (starts[k].cost < c) {
      pose = starts[k].patientToSource;
      c = starts[k].cost;
      stop += " (its start kept)";
    }
    if (c <= best) { // the cheapest start's result wins
      best = c;
      res.found = true;
      res.patientToSource = pose;
      res.cost = c;
      res.stop = starts.size() > 1
                     ? "start " + std::to_string(k + 1) + " of " + std::to_string(starts.size()) + ": " + stop
                     : stop;
    }
    report(res.evaluations, c, double(k + 1) / double(starts.size()));
  }
  return res;
}

// ---- Stage 2 ----

FineStageOptions fineStageOptions(const FluoroCTRegistrationOptions& o) {
  FineStageOptions f;
  f.parameters = o.parameters;
  f.halfWidth = o.fineHalfWidth;
  f.maxEvaluations = o.fineMaxEvaluations;
  f.xtolRel = o.fineXtolRel;
  f.threads = o.threads;
  return f;
}

FineStageResult runFineStage(const RegistrationLevel& L, const Vec3& centrePatient, const Mat4& start,
                             const FineStageOptions& o, const RunControl& control) {
  const int threads = threadCount(o.threads);
  FineStageResult res;
  StageReporter report{control, stage_names::fine};
  report(0, nan, 0);
  if (control.cancelled()) {
    res.cancelled = true;
    return res;
  }
  const PoseParameterization param(start, centrePatient, o.parameters, o.halfWidth);
  cv::Mat drr;
  BobyqaOptions bo;
  bo.lowerBounds = Eigen::VectorXd::Constant(6, -1);
  bo.upperBounds = Eigen::VectorXd::Constant(6, 1);
  bo.initialStep = Eigen::VectorXd::Constant(6, 0.25);
  bo.maxEvaluations = o.maxEvaluations;
  bo.xtolRel = o.xtolRel;
  bo.ftolRel = 1e-6;
  // Progress: BOBYQA has no measure of how far it is; it usually stops after ~50 evaluations
  // (bench register), hence this saturating estimate.
  bo.onEvaluation = [&](const BobyqaEvaluation& e) {
    report(e.evaluations, e.bestF, 1 - std::exp(-double(e.evaluations) / 40));
    return !control.cancelled();
  };
  bool haveStart = false; // NLopt evaluates the start first; keep that value for 12.c
  const BobyqaResult br = minimizeBobyqa(
      [&](const Eigen::VectorXd& u) {
        const double c = L.cost(param.patientToSourceScaled(u), drr, threads);
        if (!haveStart && u.isZero(0)) {
          res.startCost = c;
          haveStart = true;
        }
        return c;
      },
      Eigen::VectorXd::Zero(6), bo);
  res.evaluations = br.evaluations;
  if (br.stopped) {
    res.cancelled = true;
    return res;
  }
  if (!haveStart) res.startCost = L.cost(start, drr, threads);
  res.patientToSource = param.patientToSourceScaled(br.x);
  res.cost = br.f;
  res.stop = br.codeName;
  report(res.evaluations, res.cost, 1);
  return res;
}

} // namespace mtfn

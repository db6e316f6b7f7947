#pragma once
// (mu/mu_w, lambda)-CMA-ES with Hansen's defaults (Docs/Algorithms.md §10; Hansen, "The CMA
// Evolution Strategy: A Tutorial", arXiv:1604.00772, 2016): weighted recombination,
// cumulative step-size adaptation (CSA), rank-one + rank-mu covariance update, optional
// active update (negative weights), lazy eigendecomposition. Minimises.
//
// Why not pagmo (Debian's libpagmo-dev 2.19, pagmo::cmaes): its cmaes takes one scalar
// sigma0 (as a fraction of the box) instead of per-parameter initial deviations, requires
// finite box bounds on every problem, has no evaluation budget (only a generation count),
// no condition-number or TolUpX stop, returns its population's best rather than the
// distribution mean xreg uses, and pulls TBB and Boost into the engine. Writing the
// update on Eigen (which the engine already uses) is ~300 lines and lets the test compare
// against an independent implementation (python3-cmaes) with the same formula set.
//
// Units: whatever the caller's parameters are (registration: the scaled pose parameters
// of PoseParameterization). Candidates are handed to the objective one generation at a
// time, so the caller can render the lambda DRRs in parallel.
#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <limits>
#include <string>

namespace mtfn {

/// What minimizeCmaEs tells CmaEsOptions::onGeneration after a generation is evaluated.
struct CmaEsGeneration {
  int generation = 0;                                     ///< 1, 2, ...
  long evaluations = 0;                                   ///< so far, this generation's included
  double bestF = std::numeric_limits<double>::infinity(); ///< the best cost so far
  double sigma = 0;                                       ///< the step size that sampled this generation
  double maxStdDev = 0; ///< its largest per-parameter deviation, max_i sigma sqrt(C_ii)
};

/// The strategy constants for dimension n and population lambda (tutorial formulas).
struct CmaEsParameters {
  int n = 0, lambda = 0, mu = 0;
  Eigen::VectorXd weights; ///< lambda entries: mu positive ones summing to 1, then the
                           ///< negative ones (active) or zeros (not active)
  double muEff = 0, cSigma = 0, dSigma = 0, cc = 0, c1 = 0, cMu = 0, chiN = 0;
  int eigenInterval = 1; ///< generations between eigendecompositions of C
};
/// lambda <= 0 means the default 4 + floor(3 ln n). active: negative weights for the
/// lambda - mu worst (tutorial eq. 53, as pycma and python3-cmaes do by default).
CmaEsParameters cmaEsParameters(int n, int lambda = 0, bool active = true);

struct CmaEsOptions {
  int populationSize = 0;       ///< lambda; 0 = 4 + floor(3 ln n)
  bool activeCovariance = true; ///< negative recombination weights in the C update
  std::uint64_t seed = 1;       ///< RNG seed (std::mt19937_64); same seed, same run
  /// Optional box (both empty, or both of size n with lower <= upper; infinite entries
  /// allowed). A candidate outside is first resampled up to maxResampling times (xreg's
  /// cmaes_ReSampleSingle); if it is still outside, the objective is evaluated at the
  /// candidate clipped to the box (so the objective never sees a point outside) and it is
  /// ranked by f(clipped) + 2 delta sum_i ((x_i - clipped_i) / (sigma sqrt(C_ii)))^2,
  /// delta the median over recent generations of the interquartile range of f (Hansen's
  /// boundary penalty, simplified: no adaptive weight increase). The update uses the
  /// unclipped sample, so the steps CSA sees stay Gaussian; the mean may sit slightly
  /// outside during the run and the result is clipped. (Updating with the clipped points
  /// instead lets CSA blow sigma up when the optimum lies on a bound: observed, a TolUpX
  /// stop after ~80 generations with the minimum at a box corner.)
  Eigen::VectorXd lowerBounds, upperBounds;
  int maxResampling = 0;
  long maxEvaluations = 0; ///< 0 = 900 (n + 3)^2; never exceeded (whole generations)
  double stopFitness = -std::numeric_limits<double>::infinity(); ///< stop when best f <= this
  /// Stop when the range of the current generation's f and the best f of the last
  /// 10 + ceil(30 n / lambda) generations is <= tolFun (checked once that many have run).
  double tolFun = 1e-12;
  /// Stop when sigma sqrt(C_ii) < tolX and sigma |p_c,i| < tolX for every i (0 = off).
  double tolX = 0;
  double tolUpXFactor = 1e3;  ///< stop when sigma sqrt(C_ii) > factor * sigma0_i
  double maxCondition = 1e14; ///< stop when cond(C) exceeds this
  /// Optional, called once per generation right after its candidates are evaluated, on the
  /// calling thread: progress reports, and a stop (return false: stopReason "stopped", x the
  /// mean that sampled the generation, no update made) for cancellation. A hook that returns
  /// true leaves the run bit-identical to none.
  std::function<bool(const CmaEsGeneration&)> onGeneration;
};

struct CmaEsResult {
  Eigen::VectorXd x;     ///< the final distribution mean (the solution, as xreg returns),
                         ///< clipped to the box
  Eigen::VectorXd bestX; ///< the best candidate evaluated
  double bestF = std::numeric_limits<double>::infinity();
  long evaluations = 0;
  int generations = 0;
  std::string stopReason;     ///< "stopFitness", "maxEvaluations", "tolFun", "tolX", "tolUpX", "conditionNumber",
                              ///< "stopped" (onGeneration)
  double sigma = 0;           ///< final step size
  Eigen::VectorXd stdDevs;    ///< final sigma sqrt(C_ii) per parameter
  Eigen::MatrixXd covariance; ///< final C (without sigma^2)
  double conditionNumber = 1; ///< max/min eigenvalue of the final C
};

/// Called once per generation with the lambda candidates as the columns of an n x lambda
/// matrix; must fill values (resized to lambda by the caller) with their costs. NaN costs
/// rank last (as +inf). Exceptions propagate out of minimizeCmaEs.
using BatchObjective = std::function<void(const Eigen::MatrixXd& candidates, Eigen::VectorXd& values)>;

/// Minimise from mean x0 with per-parameter initial standard deviations sigma0 (> 0, as
/// c-cmaes: sigma = sqrt(mean sigma0_i^2), C = diag(sigma0_i^2) / sigma^2). Throws
/// InputError for mismatched sizes, sigma0 <= 0 or not finite, bad bounds, x0 outside the box.
CmaEsResult minimizeCmaEs(const BatchObjective& objective, const Eigen::VectorXd& x0, const Eigen::VectorXd& sigma0,
                          const CmaEsOptions& options = {});

} // namespace mtfn

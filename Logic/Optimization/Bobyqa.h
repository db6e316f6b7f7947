#pragma once
// A thin wrapper on NLopt's LN_BOBYQA (Powell's bound-constrained quadratic-model
// method; Docs/Algorithms.md §11), used for the fine registration level. Minimises.
//
// NLopt stays out of this header (the engine links it privately). Units: the caller's
// parameters (registration: PoseParameterization's scaled parameters).
//
// Tolerances as NLopt defines them: NLopt rescales the variables so the initial steps are
// equal, and BOBYQA's final trust radius is xtolRel times the initial step, so xtolRel is
// relative to the initial step (not to |x|).
#include <Eigen/Core>

#include <functional>
#include <limits>
#include <string>

namespace mtfn {

/// What minimizeBobyqa tells BobyqaOptions::onEvaluation after each evaluation.
struct BobyqaEvaluation {
  long evaluations = 0; ///< so far, this one included
  double f = 0;         ///< this evaluation's cost (after the nanCost substitution)
  double bestF = 0;     ///< the best so far
};

struct BobyqaOptions {
  Eigen::VectorXd lowerBounds, upperBounds; ///< required, one entry per parameter, finite
  /// Initial step per parameter (> 0). Empty: NLopt's default from the bounds (with x0 at
  /// the centre of a symmetric box, a quarter of the box width).
  Eigen::VectorXd initialStep;
  double xtolRel = 1e-4;
  double ftolRel = 1e-4;
  double ftolAbs = -1;     ///< <= 0: off
  long maxEvaluations = 0; ///< 0: no limit
  /// What the optimiser sees when the objective returns NaN (or +-inf): a large finite
  /// cost, so a DRR that fails for one pose does not stop the run.
  double nanCost = 1e10;
  /// Optional, called after every evaluation on the calling thread: progress reports, and a
  /// stop (return false: NLopt's forced stop, code FORCED_STOP, `stopped` set, the best point
  /// so far returned) for cancellation. A hook that returns true changes nothing.
  std::function<bool(const BobyqaEvaluation&)> onEvaluation;
};

struct BobyqaResult {
  Eigen::VectorXd x;                                   ///< best point found (inside the box)
  double f = std::numeric_limits<double>::quiet_NaN(); ///< its cost
  long evaluations = 0;
  int code = 0;                ///< nlopt::result as an integer (> 0 success, < 0 failure)
  std::string codeName;        ///< e.g. "XTOL_REACHED", "ROUNDOFF_LIMITED"
  bool converged = false;      ///< code > 0, or ROUNDOFF_LIMITED (treated as convergence, as xreg does)
  bool stopped = false;        ///< onEvaluation asked to stop
  Eigen::VectorXd initialStep; ///< the step NLopt used
};

using BobyqaObjective = std::function<double(const Eigen::VectorXd& x)>;

/// Minimise from x0 (inside the box). Every point handed to the objective lies inside the
/// box (NLopt's BOBYQA keeps to it; the wrapper also projects, against rounding). Throws
/// InputError for mismatched sizes, missing/inverted/infinite bounds, x0 outside, a step
/// <= 0; ProcessingError when NLopt fails (invalid arguments, out of memory); exceptions
/// from the objective propagate.
BobyqaResult minimizeBobyqa(const BobyqaObjective& objective, const Eigen::VectorXd& x0, const BobyqaOptions& options);

} // namespace mtfn

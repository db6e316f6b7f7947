#include "Optimization/Bobyqa.h"

#include "Core/Error.h"

#include <nlopt.hpp>

#include <cmath>
#include <exception>
#include <vector>

namespace mtfn {
namespace {

std::string resultName(nlopt::result r) {
  switch (r) {
    case nlopt::FAILURE: return "FAILURE";
    case nlopt::INVALID_ARGS: return "INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED: return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "FORCED_STOP";
    case nlopt::SUCCESS: return "SUCCESS";
    case nlopt::STOPVAL_REACHED: return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "MAXTIME_REACHED";
    default: return "UNKNOWN(" + std::to_string(int(r)) + ")";
  }
}

struct Context {
  const BobyqaObjective* objective = nullptr;
  const std::function<bool(const BobyqaEvaluation&)>* onEvaluation = nullptr;
  bool stopped = false;
  const Eigen::VectorXd* lo = nullptr;
  const Eigen::VectorXd* hi = nullptr;
  double nanCost = 0;
  long evaluations = 0;
  std::exception_ptr error;
  Eigen::VectorXd bestX;
  double bestF = std::numeric_limits<double>::infinity();
};

double callback(unsigned n, const double* x, double* /*grad*/, void* data) {
  auto* c = static_cast<Context*>(data);
  Eigen::VectorXd v(n);
  for (unsigned i = 0; i < n; ++i) v[i] = std::min(std::max(x[i], (*c->lo)[i]), (*c->hi)[i]);
  double f;
  try {
    f = (*c->objective)(v);
  } catch (...) {
    c->error = std::current_exception();
    throw nlopt::forced_stop();
  }
  ++c->evaluations;
  if (!std::isfinite(f)) f = c->nanCost;
  if (f < c->bestF || c->bestX.size() == 0) {
    c->bestF = f;
    c->bestX = v;
  }
  if (c->onEvaluation && *c->onEvaluation && !(*c->onEvaluation)({c->evaluations, f, c->bestF})) {
    c->stopped = true;
    throw nlopt::forced_stop(); // NLopt's C++ wrapper turns it into force_stop()
  }
  return f;
}

} // namespace

BobyqaResult minimizeBobyqa(const BobyqaObjective& objective, const Eigen::VectorXd& x0, const BobyqaOptions& o) {
  const int n = int(x0.size());
  if (n < 1) throw InputError("BOBYQA: empty start point");
  if (o.lowerBounds.size() != n || o.upperBounds.size() != n)
    throw InputError("BOBYQA: lower and upper bounds are required, one entry per parameter");
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(o.lowerBounds[i]) || !std::isfinite(o.upperBounds[i]) || o.lowerBounds[i] >= o.upperBounds[i])
      throw InputError("BOBYQA: bounds of parameter " + std::to_string(i) + " must be finite with lower < upper");
    if (!(x0[i] >= o.lowerBounds[i] && x0[i] <= o.upperBounds[i]))
      throw InputError("BOBYQA: start point outside the bounds for parameter " + std::to_string(i));
  }
  if (o.initialStep.size() != 0) {
    if (o.initialStep.size() != n) throw InputError("BOBYQA: initial step must have one entry per parameter");
    for (int i = 0; i < n; ++i)
      if (!(o.initialStep[i] > 0) || !std::isfinite(o.initialStep[i]))
        throw InputError("BOBYQA: initial step must be finite and > 0");
  }
  if (n < 2) throw InputError("BOBYQA: needs at least 2 parameters (NLopt's BOBYQA)");

  nlopt::opt opt(nlopt::LN_BOBYQA, unsigned(n));
  auto toStd = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  opt.set_lower_bounds(toStd(o.lowerBounds));
  opt.set_upper_bounds(toStd(o.upperBounds));
  opt.set_xtol_rel(o.xtolRel);
  opt.set_ftol_rel(o.ftolRel);
  opt.set_ftol_abs(o.ftolAbs > 0 ? o.ftolAbs : -1);
  if (o.maxEvaluations > 0) opt.set_maxeval(int(std::min<long>(o.maxEvaluations, 2000000000L)));
  std::vector<double> x = toStd(x0);
  if (o.initialStep.size() != 0) opt.set_initial_step(toStd(o.initialStep));

  BobyqaResult res;
  {
    std::vector<double> dx(static_cast<size_t>(n));
    opt.get_initial_step(x, dx);
    res.initialStep = Eigen::Map<Eigen::VectorXd>(dx.data(), n);
  }

  Context ctx;
  ctx.objective = &objective;
  ctx.lo = &o.lowerBounds;
  ctx.hi = &o.upperBounds;
  ctx.nanCost = o.nanCost;
  ctx.onEvaluation = &o.onEvaluation;
  opt.set_min_objective(callback, &ctx);
  double f = 0;
  nlopt::result r;
  try {
    r = opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) { r = nlopt::ROUNDOFF_LIMITED; } catch (const nlopt::forced_stop&) {
    if (ctx.error) std::rethrow_exception(ctx.error);
    r = nlopt::FORCED_STOP;
  } catch (const std::invalid_argument& e) {
    throw ProcessingError(std::string("BOBYQA: NLopt refused the arguments: ") + e.what());
  } catch (const std::bad_alloc&) {
    throw ProcessingError("BOBYQA: NLopt ran out of memory");
  } catch (const std::runtime_error& e) {
    if (ctx.error) std::rethrow_exception(ctx.error);
    throw ProcessingError(std::string("BOBYQA: NLopt failed: ") + e.what());
  }
  if (ctx.error) std::rethrow_exception(ctx.error);

  res.code = int(r);
  res.codeName = resultName(r);
  res.converged = r > 0 || r == nlopt::ROUNDOFF_LIMITED;
  res.evaluations = ctx.evaluations;
  res.stopped = ctx.stopped;
  // The best point the objective saw (NLopt's x is the same point when it returns normally;
  // after ROUNDOFF_LIMITED x may not be filled in).
  res.x = ctx.bestX.size() ? ctx.bestX : x0;
  res.f = ctx.bestX.size() ? ctx.bestF : std::numeric_limits<double>::quiet_NaN();
  return res;
}

} // namespace mtfn

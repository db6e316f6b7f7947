#include "Optimization/CmaEs.h"

#include "Core/Error.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <random>
#include <vector>

namespace mtfn {

CmaEsParameters cmaEsParameters(int n, int lambda, bool active) {
  if (n < 1) throw InputError("CMA-ES: dimension must be >= 1");
  CmaEsParameters p;
  p.n = n;
  p.lambda = lambda > 0 ? lambda : 4 + int(std::floor(3.0 * std::log(double(n))));
  if (p.lambda < 2) throw InputError("CMA-ES: population size must be >= 2");
  p.mu = p.lambda / 2;
  const double dn = n;

  Eigen::VectorXd wp(p.lambda); // w'_i = ln((lambda+1)/2) - ln i
  for (int i = 0; i < p.lambda; ++i) wp[i] = std::log((p.lambda + 1) / 2.0) - std::log(i + 1.0);
  const Eigen::VectorXd pos = wp.head(p.mu);
  p.muEff = pos.sum() * pos.sum() / pos.squaredNorm();

  p.cSigma = (p.muEff + 2) / (dn + p.muEff + 5);
  p.dSigma = 1 + 2 * std::max(0.0, std::sqrt((p.muEff - 1) / (dn + 1)) - 1) + p.cSigma;
  p.cc = (4 + p.muEff / dn) / (dn + 4 + 2 * p.muEff / dn);
  p.c1 = 2 / ((dn + 1.3) * (dn + 1.3) + p.muEff);
  p.cMu = std::min(1 - p.c1, 2 * (p.muEff - 2 + 1 / p.muEff) / ((dn + 2) * (dn + 2) + p.muEff));
  p.chiN = std::sqrt(dn) * (1 - 1 / (4 * dn) + 1 / (21 * dn * dn));

  p.weights = Eigen::VectorXd::Zero(p.lambda);
  p.weights.head(p.mu) = pos / pos.sum();
  const int nNeg = p.lambda - p.mu;
  if (active && nNeg > 0) {
    const Eigen::VectorXd neg = wp.tail(nNeg); // <= 0 (the middle one may be 0)
    const double negSum = -neg.sum();
    if (negSum > 0) {
      const double muEffMinus = neg.sum() * neg.sum() / neg.squaredNorm();
      double alpha = std::min(1 + p.c1 / p.cMu, 1 + 2 * muEffMinus / (p.muEff + 2));
      alpha = std::min(alpha, (1 - p.c1 - p.cMu) / (dn * p.cMu));
      p.weights.tail(nNeg) = alpha / negSum * neg;
    }
  }
  p.eigenInterval = std::max(1, int(std::floor(1.0 / (10.0 * dn * (p.c1 + p.cMu)))));
  return p;
}

namespace {

struct Ranked {
  double f;
  int index;
};

} // namespace

CmaEsResult minimizeCmaEs(const BatchObjective& objective, const Eigen::VectorXd& x0, const Eigen::VectorXd& sigma0,
                          const CmaEsOptions& options) {
  const int n = int(x0.size());
  if (n < 1) throw InputError("CMA-ES: empty start point");
  if (sigma0.size() != n) throw InputError("CMA-ES: sigma0 must have one entry per parameter");
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x0[i])) throw InputError("CMA-ES: start point not finite");
    if (!(sigma0[i] > 0) || !std::isfinite(sigma0[i])) throw InputError("CMA-ES: sigma0 must be finite and > 0");
  }
  const bool bounded = options.lowerBounds.size() > 0 || options.upperBounds.size() > 0;
  if (bounded) {
    if (options.lowerBounds.size() != n || options.upperBounds.size() != n)
      throw InputError("CMA-ES: bounds must both have one entry per parameter");
    for (int i = 0; i < n; ++i) {
      if (std::isnan(options.lowerBounds[i]) || std::isnan(options.upperBounds[i]) ||
          options.lowerBounds[i] > options.upperBounds[i])
        throw InputError("CMA-ES: lower bound above upper bound (or NaN) for parameter " + std::to_string(i));
      if (x0[i] < options.lowerBounds[i] || x0[i] > options.upperBounds[i])
        throw InputError("CMA-ES: start point outside the bounds for parameter " + std::to_string(i));
    }
  }

  const CmaEsParameters p = cmaEsParameters(n, options.populationSize, options.activeCovariance);
  const int lambda = p.lambda;
  const long maxEvals = options.maxEvaluations > 0 ? options.maxEvaluations : 900L * (n + 3) * (n + 3);
  const double wSum = p.weights.sum();

  // State. c-cmaes' reading of per-coordinate initial deviations.
  Eigen::VectorXd mean = x0;
  double sigma = std::sqrt(sigma0.squaredNorm() / n);
  Eigen::MatrixXd C = (sigma0.array().square() / (sigma * sigma)).matrix().asDiagonal();
  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd D = (sigma0.array() / sigma).matrix(); // sqrt of eigenvalues of C
  Eigen::VectorXd pSigma = Eigen::VectorXd::Zero(n), pc = Eigen::VectorXd::Zero(n);

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);

  CmaEsResult res;
  const int histLen = 10 + int(std::ceil(30.0 * n / lambda));
  std::deque<double> bestHistory;

  Eigen::MatrixXd X(n, lambda), Xe(n, lambda), Y(n, lambda); // sampled, evaluated, steps
  std::deque<double> iqrHistory;
  Eigen::VectorXd values(lambda);
  std::vector<Ranked> order(static_cast<size_t>(lambda));
  int lastEigen = 0;

  while (true) {
    if (res.evaluations + lambda > maxEvals) {
      res.stopReason = "maxEvaluations";
      break;
    }
    // Sample (resampling, then clipping into the box for the evaluation).
    const Eigen::MatrixXd BD = B * D.asDiagonal();
    for (int k = 0; k < lambda; ++k) {
      Eigen::VectorXd x(n);
      for (int attempt = 0;; ++attempt) {
        Eigen::VectorXd z(n);
        for (int i = 0; i < n; ++i) z[i] = normal(rng);
        x = mean + sigma * (BD * z);
        if (!bounded || attempt >= options.maxResampling) break;
        if (((x.array() >= options.lowerBounds.array()) && (x.array() <= options.upperBounds.array())).all()) break;
      }
      X.col(k) = x;
      Xe.col(k) = bounded ? Eigen::VectorXd(x.cwiseMax(options.lowerBounds).cwiseMin(options.upperBounds)) : x;
    }
    values.setConstant(std::numeric_limits<double>::quiet_NaN());
    objective(Xe, values);
    if (values.size() != lambda) throw InputError("CMA-ES: the objective returned the wrong number of values");
    res.evaluations += lambda;
    ++res.generations;

    std::vector<double> finite;
    double genBest = std::numeric_limits<double>::infinity(), genWorst = -genBest;
    for (int k = 0; k < lambda; ++k) {
      const double f = std::isnan(values[k]) ? std::numeric_limits<double>::infinity() : values[k];
      genBest = std::min(genBest, f);
      genWorst = std::max(genWorst, f);
      order[size_t(k)] = {f, k};
      if (std::isfinite(f)) finite.push_back(f);
      if (f < res.bestF || res.bestX.size() == 0) {
        res.bestF = f;
        res.bestX = Xe.col(k);
      }
    }
    if (options.onGeneration) {
      CmaEsGeneration g;
      g.generation = res.generations;
      g.evaluations = res.evaluations;
      g.bestF = res.bestF;
      g.sigma = sigma;
      g.maxStdDev = sigma * std::sqrt(std::max(C.diagonal().maxCoeff(), 0.0));
      if (!options.onGeneration(g)) {
        res.stopReason = "stopped";
        break;
      }
    }
    if (bounded) {
      // Boundary penalty for the clipped candidates (ranking only).
      if (finite.size() >= 2) {
        std::sort(finite.begin(), finite.end());
        auto q = [&](double t) { return finite[size_t(std::lround(t * double(finite.size() - 1)))]; };
        iqrHistory.push_back(q(0.75) - q(0.25));
        if (int(iqrHistory.size()) > 20 + (3 * n) / lambda) iqrHistory.pop_front();
      }
      double delta = 0;
      if (!iqrHistory.empty()) {
        std::vector<double> h(iqrHistory.begin(), iqrHistory.end());
        std::nth_element(h.begin(), h.begin() + long(h.size() / 2), h.end());
        delta = h[h.size() / 2];
      }
      const Eigen::VectorXd sd = sigma * C.diagonal().cwiseMax(1e-300).cwiseSqrt();
      for (int k = 0; k < lambda; ++k) {
        const double d2 = ((X.col(k) - Xe.col(k)).array() / sd.array()).square().sum();
        if (d2 > 0) order[size_t(k)].f += 2 * delta * d2;
      }
    }
    std::stable_sort(order.begin(), order.end(), [](const Ranked& a, const Ranked& b) {
      if (a.f != b.f) return a.f < b.f;
      return a.index < b.index;
    });

    // Recombination.
    for (int k = 0; k < lambda; ++k) Y.col(k) = (X.col(order[size_t(k)].index) - mean) / sigma;
    Eigen::VectorXd yw = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < p.mu; ++i) yw += p.weights[i] * Y.col(i);
    mean += sigma * yw; // c_m = 1

    // C^{-1/2} = B D^{-1} B^T
    const Eigen::MatrixXd invSqrtC = B * D.cwiseInverse().asDiagonal() * B.transpose();
    pSigma = (1 - p.cSigma) * pSigma + std::sqrt(p.cSigma * (2 - p.cSigma) * p.muEff) * (invSqrtC * yw);
    const double psNorm = pSigma.norm();
    const double hsLeft = psNorm / std::sqrt(1 - std::pow(1 - p.cSigma, 2.0 * (res.generations + 1)));
    const double hSigma = hsLeft < (1.4 + 2.0 / (n + 1)) * p.chiN ? 1.0 : 0.0;
    pc = (1 - p.cc) * pc + hSigma * std::sqrt(p.cc * (2 - p.cc) * p.muEff) * yw;

    const double deltaH = (1 - hSigma) * p.cc * (2 - p.cc);
    Eigen::MatrixXd rankMu = Eigen::MatrixXd::Zero(n, n);
    for (int k = 0; k < lambda; ++k) {
      double w = p.weights[k];
      if (w == 0) continue;
      if (w < 0) w *= n / std::max((invSqrtC * Y.col(k)).squaredNorm(), 1e-300);
      rankMu.noalias() += w * Y.col(k) * Y.col(k).transpose();
    }
    C = (1 + p.c1 * deltaH - p.c1 - p.cMu * wSum) * C + p.c1 * pc * pc.transpose() + p.cMu * rankMu;

    sigma *= std::exp((p.cSigma / p.dSigma) * (psNorm / p.chiN - 1));

    // Eigendecomposition (symmetrised; eigenvalues floored).
    if (res.generations - lastEigen >= p.eigenInterval) {
      lastEigen = res.generations;
      C = 0.5 * (C + C.transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
      Eigen::VectorXd ev = es.eigenvalues().cwiseMax(1e-300);
      B = es.eigenvectors();
      D = ev.cwiseSqrt();
    }

    // Termination.
    bestHistory.push_back(genBest);
    if (int(bestHistory.size()) > histLen) bestHistory.pop_front();
    if (genBest <= options.stopFitness) {
      res.stopReason = "stopFitness";
      break;
    }
    if (res.generations >= histLen) {
      double lo = genBest, hi = genWorst;
      for (double v : bestHistory) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      if (hi - lo <= options.tolFun) {
        res.stopReason = "tolFun";
        break;
      }
    }
    const Eigen::VectorXd sd = sigma * C.diagonal().cwiseMax(0).cwiseSqrt();
    if (options.tolX > 0 && (sd.array() < options.tolX).all() && ((sigma * pc.array().abs()) < options.tolX).all()) {
      res.stopReason = "tolX";
      break;
    }
    if ((sd.array() > options.tolUpXFactor * sigma0.array()).any()) {
      res.stopReason = "tolUpX";
      break;
    }
    const double dmax = D.maxCoeff(), dmin = D.minCoeff();
    if (dmax * dmax > options.maxCondition * dmin * dmin) {
      res.stopReason = "conditionNumber";
      break;
    }
  }

  res.x = bounded ? Eigen::VectorXd(mean.cwiseMax(options.lowerBounds).cwiseMin(options.upperBounds)) : mean;
  res.sigma = sigma;
  res.covariance = C;
  res.stdDevs = sigma * C.diagonal().cwiseMax(0).cwiseSqrt();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (C + C.transpose()), Eigen::EigenvaluesOnly);
  const double emin = es.eigenvalues().minCoeff(), emax = es.eigenvalues().maxCoeff();
  res.conditionNumber = emin > 0 ? emax / emin : std::numeric_limits<double>::infinity();
  if (res.bestX.size() == 0) res.bestX = mean;
  return res;
}

} // namespace mtfn

// Oracles of Docs/Algorithms.md §10 for CMA-ES, with python3-cmaes (CyberAgent's cmaes 0.9.1,
// Debian package python3-cmaes) as the independent implementation. Both use the 2016
// tutorial formulas with active (negative) weights.
#include "Core/Error.h"
#include "Optimization/CmaEs.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace mtfn;
using Eigen::VectorXd;

double sphere(const VectorXd& x) { return x.squaredNorm(); }
double ellipsoid(const VectorXd& x) {
  const int n = int(x.size());
  double s = 0;
  for (int i = 0; i < n; ++i) s += std::pow(10.0, 6.0 * i / (n - 1)) * x[i] * x[i];
  return s;
}
double rosenbrock(const VectorXd& x) {
  double s = 0;
  for (int i = 0; i + 1 < x.size(); ++i) s += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
  return s;
}

template <class F>
BatchObjective batch(F f) {
  return [f](const Eigen::MatrixXd& X, VectorXd& v) {
    for (int k = 0; k < X.cols(); ++k) v[k] = f(VectorXd(X.col(k)));
  };
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

TEST(OptimizationCmaEs, Oracle10dStrategyConstantsN6) {
  const CmaEsParameters p = cmaEsParameters(6);
  EXPECT_EQ(p.lambda, 9);
  EXPECT_EQ(p.mu, 4);
  EXPECT_NEAR(p.weights[0], 0.49374, 1e-5);
  EXPECT_NEAR(p.weights.head(4).sum(), 1.0, 1e-15);
  EXPECT_NEAR(p.muEff, 2.84061, 1e-5);
  EXPECT_NEAR(p.cSigma, 0.34974, 1e-5);
  EXPECT_NEAR(p.dSigma, 1.34974, 1e-5);
  EXPECT_NEAR(p.cc, 0.40865, 1e-5);
  EXPECT_NEAR(p.c1, 0.03563, 1e-5);
  EXPECT_NEAR(p.cMu, 0.03569, 1e-5);
  EXPECT_NEAR(p.chiN, 2.35067, 1e-5);
  // Active weights: the worst are negative, the middle one (i = (lambda+1)/2) is 0.
  EXPECT_EQ(p.weights[4], 0.0);
  EXPECT_LT(p.weights[8], 0.0);
  const CmaEsParameters q = cmaEsParameters(6, 9, false);
  EXPECT_EQ(q.weights.tail(5).cwiseAbs().sum(), 0.0);

  const CmaEsParameters big = cmaEsParameters(6, 100);
  EXPECT_EQ(big.mu, 50);
  EXPECT_NEAR(big.muEff, 26.967, 1e-3);
  EXPECT_NEAR(big.cSigma, 0.76295, 1e-5);
  EXPECT_NEAR(big.dSigma, 3.61497, 1e-5);
  EXPECT_NEAR(big.cc, 0.44734, 1e-5);
  EXPECT_NEAR(big.c1, 0.02492, 1e-5);
  EXPECT_NEAR(big.cMu, 0.54973, 1e-5);
}

TEST(OptimizationCmaEs, Oracle10aSphereEverySeed) {
  CmaEsOptions o;
  o.stopFitness = 1e-10;
  for (std::uint64_t seed = 1; seed <= 25; ++seed) {
    o.seed = seed;
    const CmaEsResult r = minimizeCmaEs(batch(sphere), VectorXd::Ones(6), VectorXd::Constant(6, 0.3), o);
    EXPECT_EQ(r.stopReason, "stopFitness") << "seed " << seed;
    EXPECT_LT(r.bestF, 1e-10);
    EXPECT_LT(r.x.norm(), 1e-4);
  }
}

TEST(OptimizationCmaEs, Oracle10bRosenbrock) {
  for (int n : {2, 6, 10}) {
    CmaEsOptions o;
    o.stopFitness = 1e-8;
    o.maxEvaluations = 100000;
    int ok = 0;
    const int runs = n == 10 ? 10 : 25;
    for (int seed = 1; seed <= runs; ++seed) {
      o.seed = std::uint64_t(seed);
      const CmaEsResult r = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(n), VectorXd::Constant(n, 0.5), o);
      if (r.bestF < 1e-8 && (r.bestX - VectorXd::Ones(n)).norm() < 1e-3) ++ok;
    }
    // One run in 25 may end in Rosenbrock's local minimum near (-1, 1, ..., 1) for n >= 4.
    EXPECT_GE(ok, runs - (n >= 4 ? 1 : 0)) << "n = " << n;
  }
}

TEST(OptimizationCmaEs, Oracle10cEllipsoidLearnsTheHessianShape) {
  CmaEsOptions o;
  o.stopFitness = 1e-10;
  o.seed = 3;
  const CmaEsResult r = minimizeCmaEs(batch(ellipsoid), VectorXd::Ones(6), VectorXd::Constant(6, 0.3), o);
  EXPECT_EQ(r.stopReason, "stopFitness");
  EXPECT_LT(r.x.norm(), 1e-3);
  EXPECT_GT(r.conditionNumber, 0.3e6);
  EXPECT_LT(r.conditionNumber, 3e6);
}

TEST(OptimizationCmaEs, SeededRunsAreReproducibleBitForBit) {
  CmaEsOptions o;
  o.seed = 12345;
  o.maxEvaluations = 3000;
  const CmaEsResult a = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(5), VectorXd::Constant(5, 0.5), o);
  const CmaEsResult b = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(5), VectorXd::Constant(5, 0.5), o);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.stopReason, b.stopReason);
  EXPECT_EQ(a.sigma, b.sigma);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(a.x[i], b.x[i]);
    EXPECT_EQ(a.bestX[i], b.bestX[i]);
  }
  o.seed = 54321;
  const CmaEsResult c = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(5), VectorXd::Constant(5, 0.5), o);
  EXPECT_NE(a.x[0], c.x[0]);
}

TEST(OptimizationCmaEs, BatchCallbackSeesWholeGenerations) {
  CmaEsOptions o;
  o.populationSize = 100;
  o.maxEvaluations = 1000;
  long calls = 0;
  const CmaEsResult r = minimizeCmaEs(
      [&](const Eigen::MatrixXd& X, VectorXd& v) {
        ++calls;
        EXPECT_EQ(X.rows(), 6);
        EXPECT_EQ(X.cols(), 100);
        EXPECT_EQ(v.size(), 100);
        for (int k = 0; k < X.cols(); ++k) v[k] = sphere(X.col(k));
      },
      VectorXd::Ones(6), VectorXd::Constant(6, 0.3), o);
  EXPECT_EQ(r.stopReason, "maxEvaluations");
  EXPECT_EQ(r.evaluations, 1000);
  EXPECT_EQ(calls, 10);
}

// The per-generation hook: called once per generation in order with the evaluations so far
// and the best cost so far (both monotone); returning true changes nothing (bit-identical);
// returning false stops right after that generation's evaluation.
TEST(OptimizationCmaEs, GenerationHookReportsAndStops) {
  CmaEsOptions o;
  o.seed = 3;
  o.maxEvaluations = 2000;
  const CmaEsResult plain = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(4), VectorXd::Constant(4, 0.5), o);
  std::vector<CmaEsGeneration> seen;
  o.onGeneration = [&](const CmaEsGeneration& g) {
    seen.push_back(g);
    return true;
  };
  const CmaEsResult hooked = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(4), VectorXd::Constant(4, 0.5), o);
  EXPECT_EQ(hooked.evaluations, plain.evaluations);
  EXPECT_EQ(hooked.stopReason, plain.stopReason);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(hooked.x[i], plain.x[i]);
  ASSERT_EQ(int(seen.size()), plain.generations);
  const int lambda = cmaEsParameters(4).lambda;
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].generation, int(k) + 1);
    EXPECT_EQ(seen[k].evaluations, long(k + 1) * lambda);
    EXPECT_GT(seen[k].sigma, 0);
    EXPECT_GT(seen[k].maxStdDev, 0);
    if (k > 0) { EXPECT_LE(seen[k].bestF, seen[k - 1].bestF); }
  }
  EXPECT_EQ(seen.back().bestF, plain.bestF);

  // Stop after the fifth generation.
  o.onGeneration = [](const CmaEsGeneration& g) { return g.generation < 5; };
  const CmaEsResult stopped = minimizeCmaEs(batch(rosenbrock), VectorXd::Zero(4), VectorXd::Constant(4, 0.5), o);
  EXPECT_EQ(stopped.stopReason, "stopped");
  EXPECT_EQ(stopped.generations, 5);
  EXPECT_EQ(stopped.evaluations, 5 * lambda);
  EXPECT_EQ(stopped.bestF, seen[4].bestF); // the same run up to there
}

TEST(OptimizationCmaEs, PerParameterSigmaAndBounds) {
  // Minimum at (3, -3, 0.5, 0) outside the box [-1, 1]^2 x [0, 1] x [-1, 1]: the mean goes
  // to the box's corner/face; every candidate is inside.
  CmaEsOptions o;
  o.lowerBounds = VectorXd::Constant(4, -1.0);
  o.upperBounds = VectorXd::Constant(4, 1.0);
  o.lowerBounds[2] = 0;
  o.tolFun = 1e-14;
  o.seed = 7;
  VectorXd target(4);
  target << 3, -3, 0.5, 0;
  bool inside = true;
  const CmaEsResult r = minimizeCmaEs(
      [&](const Eigen::MatrixXd& X, VectorXd& v) {
        for (int k = 0; k < X.cols(); ++k) {
          inside = inside && (X.col(k).array() >= o.lowerBounds.array()).all() &&
                   (X.col(k).array() <= o.upperBounds.array()).all();
          v[k] = (X.col(k) - target).squaredNorm();
        }
      },
      VectorXd::Constant(4, 0.5), (VectorXd(4) << 0.5, 0.5, 0.2, 0.05).finished(), o);
  EXPECT_TRUE(inside);
  // At an optimum on the bounds the distribution collapses along the active coordinates,
  // so the condition-number stop is as legitimate as tolFun.
  EXPECT_TRUE(r.stopReason == "tolFun" || r.stopReason == "conditionNumber") << r.stopReason;
  EXPECT_NEAR(r.x[0], 1.0, 1e-4);
  EXPECT_NEAR(r.x[1], -1.0, 1e-4);
  EXPECT_NEAR(r.x[2], 0.5, 1e-4);
  EXPECT_NEAR(r.x[3], 0.0, 1e-4);
  EXPECT_EQ(r.bestX[0], 1.0); // clipped candidates sit exactly on the face

  // xreg's resampling keeps candidates inside too (optimum inside the box here).
  o.maxResampling = 100;
  inside = true;
  target << 0.2, -0.4, 0.5, 0.1;
  const CmaEsResult rs = minimizeCmaEs(
      [&](const Eigen::MatrixXd& X, VectorXd& v) {
        for (int k = 0; k < X.cols(); ++k) {
          inside = inside && (X.col(k).array() >= o.lowerBounds.array()).all() &&
                   (X.col(k).array() <= o.upperBounds.array()).all();
          v[k] = (X.col(k) - target).squaredNorm();
        }
      },
      VectorXd::Constant(4, 0.5), (VectorXd(4) << 0.5, 0.5, 0.2, 0.05).finished(), o);
  EXPECT_TRUE(inside);
  EXPECT_LT((rs.x - target).norm(), 1e-4) << rs.stopReason;

  EXPECT_THROW(minimizeCmaEs(batch(sphere), VectorXd::Constant(4, 2.0), VectorXd::Ones(4), o), InputError);
  EXPECT_THROW(minimizeCmaEs(batch(sphere), VectorXd::Zero(3), VectorXd::Ones(4)), InputError);
  EXPECT_THROW(minimizeCmaEs(batch(sphere), VectorXd::Zero(3), VectorXd::Zero(3)), InputError);
}

TEST(OptimizationCmaEs, NaNCostsRankLastAndTolFunStops) {
  CmaEsOptions o;
  o.seed = 2;
  const CmaEsResult r = minimizeCmaEs(
      [](const Eigen::MatrixXd& X, VectorXd& v) {
        for (int k = 0; k < X.cols(); ++k)
          v[k] = X(0, k) < -0.5 ? std::numeric_limits<double>::quiet_NaN() : sphere(X.col(k));
      },
      VectorXd::Ones(3), VectorXd::Constant(3, 0.5), o);
  EXPECT_EQ(r.stopReason, "tolFun");
  EXPECT_LT(r.x.norm(), 1e-4);
  EXPECT_TRUE(std::isfinite(r.bestF));
}

// ---- evaluation counts against python3-cmaes ------------------------------------------------

/// Median evaluations of python3-cmaes to reach f < target from x0 = 1 (n = 6), sigma 0.3,
/// default population, over `runs` seeds; < 0 when the module is missing.
double pythonMedianEvaluations(const std::string& function, int runs) {
  const std::string script =
      "import sys\n"
      "try:\n"
      "    import numpy as np\n"
      "    from cmaes import CMA\n"
      "except ImportError:\n"
      "    print('MISSING'); sys.exit(0)\n"
      "n = 6\n"
      "def sphere(x): return float(np.sum(x * x))\n"
      "def ellipsoid(x): return float(sum(10 ** (6.0 * i / (n - 1)) * x[i] ** 2 for i in range(n)))\n"
      "f = " +
      function +
      "\n"
      "counts = []\n"
      "for seed in range(1, " +
      std::to_string(runs + 1) +
      "):\n"
      "    es = CMA(mean=np.ones(n), sigma=0.3, seed=seed)\n"
      "    evals, best = 0, float('inf')\n"
      "    while best >= 1e-10 and evals < 100000:\n"
      "        sols = []\n"
      "        for _ in range(es.population_size):\n"
      "            x = es.ask(); v = f(x); sols.append((x, v)); best = min(best, v)\n"
      "        evals += es.population_size\n"
      "        es.tell(sols)\n"
      "    counts.append(evals)\n"
      "print(float(np.median(counts)))\n";
  // A private folder: ctest runs the sphere and ellipsoid tests at once, and a shared script
  // path let one read the other's script.
  const test::TempDir dir;
  const std::string path = dir.file("cmaes_reference.py");
  FILE* fs = std::fopen(path.c_str(), "w");
  if (!fs) return -2;
  std::fputs(script.c_str(), fs);
  std::fclose(fs);
  FILE* p = popen(("/usr/bin/python3 " + path + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  if (out.find("MISSING") != std::string::npos || out.empty()) return -1;
  try {
    return std::stod(out);
  } catch (...) {
    ADD_FAILURE() << "python3-cmaes reference failed:\n" << out;
    return -3;
  }
}

void compareWithPython(const std::string& name, double (*f)(const VectorXd&)) {
  const int runs = 25;
  const double ref = pythonMedianEvaluations(name, runs);
  if (ref == -1) GTEST_SKIP() << "python3 module cmaes not available (Debian package python3-cmaes)";
  ASSERT_GT(ref, 0);
  std::vector<double> ours;
  CmaEsOptions o;
  o.stopFitness = 1e-10; // python's loop stops on the first generation with best < 1e-10
  for (int seed = 1; seed <= runs; ++seed) {
    o.seed = std::uint64_t(seed);
    const CmaEsResult r = minimizeCmaEs(batch(f), VectorXd::Ones(6), VectorXd::Constant(6, 0.3), o);
    ASSERT_EQ(r.stopReason, "stopFitness");
    ours.push_back(double(r.evaluations));
  }
  const double m = median(ours);
  std::cout << name << ": median evaluations " << m << " (python3-cmaes " << ref << ")\n";
  EXPECT_GT(m, 0.7 * ref);
  EXPECT_LT(m, 1.3 * ref);
}

TEST(OptimizationCmaEs, Oracle10aEvaluationsMatchPythonCmaesOnSphere) { compareWithPython("sphere", sphere); }
TEST(OptimizationCmaEs, EvaluationsMatchPythonCmaesOnEllipsoid) { compareWithPython("ellipsoid", ellipsoid); }

} // namespace

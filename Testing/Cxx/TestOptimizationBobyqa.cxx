// Oracles of Docs/Algorithms.md §11 for the NLopt BOBYQA wrapper.
#include "Core/Error.h"
#include "Optimization/Bobyqa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace {

using namespace mtfn;
using Eigen::VectorXd;

BobyqaOptions box(int n, double half) {
  BobyqaOptions o;
  o.lowerBounds = VectorXd::Constant(n, -half);
  o.upperBounds = VectorXd::Constant(n, half);
  return o;
}

TEST(OptimizationBobyqa, Oracle11aQuadraticWithKnownMinimum) {
  const int n = 6;
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n);
  const Eigen::MatrixXd H = A * A.transpose() + Eigen::MatrixXd::Identity(n, n);
  VectorXd xs(n);
  xs << 0.3, -0.7, 1.1, -1.5, 0.2, 0.9;
  BobyqaOptions o = box(n, 3.0);
  o.xtolRel = 1e-8;
  o.ftolRel = -1; // run to the x tolerance
  const BobyqaResult r =
      minimizeBobyqa([&](const VectorXd& x) { return (x - xs).dot(H * (x - xs)); }, VectorXd::Zero(n), o);
  EXPECT_TRUE(r.converged) << r.codeName;
  EXPECT_LT((r.x - xs).norm(), 1e-6);
  EXPECT_LT(r.f, 1e-10);
  EXPECT_LT(r.evaluations, 200);
  EXPECT_FALSE(r.codeName.empty());
  // NLopt's default step with x0 at the centre of a symmetric box: a quarter of its width.
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r.initialStep[i], 1.5, 1e-12);
}

TEST(OptimizationBobyqa, Oracle11bMinimumOutsideTheBoxLandsOnTheFace) {
  const int n = 3;
  BobyqaOptions o = box(n, 1.0);
  o.initialStep = VectorXd::Constant(n, 0.25);
  VectorXd xs(n);
  xs << 2.5, -0.3, -4.0; // outside on x0 (upper) and x2 (lower)
  bool inside = true;
  const BobyqaResult r = minimizeBobyqa(
      [&](const VectorXd& x) {
        inside = inside && (x.array() >= -1.0).all() && (x.array() <= 1.0).all();
        return (x - xs).squaredNorm();
      },
      VectorXd::Zero(n), o);
  EXPECT_TRUE(inside) << "an evaluation left the box";
  EXPECT_TRUE(r.converged) << r.codeName;
  EXPECT_EQ(r.x[0], 1.0);
  EXPECT_EQ(r.x[2], -1.0);
  EXPECT_NEAR(r.x[1], -0.3, 1e-5);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r.initialStep[i], 0.25, 1e-15);
}

TEST(OptimizationBobyqa, Rosenbrock2D) {
  BobyqaOptions o = box(2, 5.0);
  o.initialStep = VectorXd::Constant(2, 0.5);
  o.xtolRel = 1e-10;
  o.ftolRel = -1;
  o.maxEvaluations = 5000;
  const BobyqaResult r =
      minimizeBobyqa([](const VectorXd& x) { return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2); },
                     (VectorXd(2) << -1.2, 1.0).finished(), o);
  EXPECT_TRUE(r.converged) << r.codeName;
  EXPECT_NEAR(r.x[0], 1.0, 1e-5);
  EXPECT_NEAR(r.x[1], 1.0, 1e-5);
  EXPECT_LE(r.evaluations, 5000);
}

TEST(OptimizationBobyqa, NaNFromTheObjectiveIsALargeCostNotACrash) {
  BobyqaOptions o = box(2, 2.0);
  o.initialStep = VectorXd::Constant(2, 0.5);
  long nanCalls = 0;
  const BobyqaResult r = minimizeBobyqa(
      [&](const VectorXd& x) {
        if (x[0] > 0.8) {
          ++nanCalls;
          return std::numeric_limits<double>::quiet_NaN();
        }
        return std::pow(x[0] - 0.5, 2) + std::pow(x[1] + 0.25, 2);
      },
      VectorXd::Zero(2), o);
  EXPECT_TRUE(std::isfinite(r.f));
  EXPECT_NEAR(r.x[0], 0.5, 1e-3);
  EXPECT_NEAR(r.x[1], -0.25, 1e-3);
  // An objective that is NaN everywhere still returns (the large cost), without throwing.
  const BobyqaResult all = minimizeBobyqa([](const VectorXd&) { return std::nan(""); }, VectorXd::Zero(2), o);
  EXPECT_EQ(all.f, o.nanCost);
  EXPECT_GT(all.evaluations, 0);
}

// The per-evaluation hook: called after each evaluation with the count and the best cost
// (monotone); returning true changes nothing; returning false stops there (FORCED_STOP,
// `stopped`, the best point so far).
TEST(OptimizationBobyqa, EvaluationHookReportsAndStops) {
  const auto f = [](const VectorXd& x) { return std::pow(x[0] - 0.5, 2) + 3 * std::pow(x[1] + 0.25, 2) + x[2] * x[2]; };
  BobyqaOptions o = box(3, 2.0);
  o.xtolRel = 1e-8;
  const BobyqaResult plain = minimizeBobyqa(f, VectorXd::Constant(3, 1.0), o);
  std::vector<BobyqaEvaluation> seen;
  o.onEvaluation = [&](const BobyqaEvaluation& e) {
    seen.push_back(e);
    return true;
  };
  const BobyqaResult hooked = minimizeBobyqa(f, VectorXd::Constant(3, 1.0), o);
  EXPECT_EQ(hooked.evaluations, plain.evaluations);
  EXPECT_EQ(hooked.codeName, plain.codeName);
  EXPECT_EQ(hooked.x, plain.x);
  EXPECT_FALSE(hooked.stopped);
  ASSERT_EQ(long(seen.size()), plain.evaluations);
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].evaluations, long(k) + 1);
    EXPECT_LE(seen[k].bestF, seen[k].f);
    if (k > 0) { EXPECT_LE(seen[k].bestF, seen[k - 1].bestF); }
  }
  EXPECT_EQ(seen.back().bestF, plain.f);

  o.onEvaluation = [](const BobyqaEvaluation& e) { return e.evaluations < 9; };
  const BobyqaResult stopped = minimizeBobyqa(f, VectorXd::Constant(3, 1.0), o);
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.codeName, "FORCED_STOP");
  EXPECT_FALSE(stopped.converged);
  EXPECT_EQ(stopped.evaluations, 9);
  EXPECT_EQ(stopped.f, seen[8].bestF); // the best of the same first 9 evaluations
}

TEST(OptimizationBobyqa, MaxEvaluationsAndErrors) {
  BobyqaOptions o = box(4, 1.0);
  o.maxEvaluations = 20;
  o.xtolRel = 1e-12;
  o.ftolRel = -1;
  const BobyqaResult r = minimizeBobyqa([](const VectorXd& x) { return std::cos(3 * x.sum()) + x.squaredNorm(); },
                                        VectorXd::Constant(4, 0.1), o);
  EXPECT_EQ(r.evaluations, 20);
  EXPECT_EQ(r.codeName, "MAXEVAL_REACHED");

  EXPECT_THROW(minimizeBobyqa([](const VectorXd&) { return 0.0; }, VectorXd::Constant(4, 2.0), o), InputError);
  BobyqaOptions bad = o;
  bad.lowerBounds.resize(0);
  EXPECT_THROW(minimizeBobyqa([](const VectorXd&) { return 0.0; }, VectorXd::Zero(4), bad), InputError);
  bad = o;
  bad.initialStep = VectorXd::Zero(4);
  EXPECT_THROW(minimizeBobyqa([](const VectorXd&) { return 0.0; }, VectorXd::Zero(4), bad), InputError);
  // An exception in the objective reaches the caller unchanged.
  EXPECT_THROW(
      minimizeBobyqa([](const VectorXd&) -> double { throw ProcessingError("drr failed"); }, VectorXd::Zero(4), o),
      ProcessingError);
}

} // namespace

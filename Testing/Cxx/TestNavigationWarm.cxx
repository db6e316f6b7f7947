// The warm re-registration's split DRR (Docs/Navigation.md "Warm re-registration"): the
// helper thread runs each posted task once and passes its exceptions on, and a level whose
// DRR is cast in two halves gives the whole image's DRR and cost, so a registration through
// it is the registration without it (oracle: the unsplit computation).
#include "Navigation/TaskPairRunner.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/RegistrationLevel.h"
#include "TestRegistrationSupport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

using namespace mtfn;

namespace {

const test::SmallTorso& torso() {
  static const test::SmallTorso t;
  return t;
}

TaskPair pairOf(TaskPairRunner& runner) {
  return [&runner](const std::function<void()>& a, const std::function<void()>& b) { runner.run(a, b); };
}

} // namespace

TEST(NavigationWarm, TaskPairRunnerRunsEachTaskOnce) {
  TaskPairRunner runner;
  std::atomic<long> first{0}, second{0};
  for (int k = 0; k < 2000; ++k) runner.run([&] { first += k; }, [&] { second += 2 * k; });
  EXPECT_EQ(first.load(), 1999L * 2000 / 2);
  EXPECT_EQ(second.load(), 1999L * 2000);
  // A second task that is slow to finish is waited for, wherever it ran.
  std::atomic<bool> done{false};
  runner.run([] {},
             [&] {
               std::this_thread::sleep_for(std::chrono::milliseconds(20));
               done = true;
             });
  EXPECT_TRUE(done.load());
}

TEST(NavigationWarm, TaskPairRunnerPassesExceptionsOn) {
  TaskPairRunner runner;
  EXPECT_THROW(runner.run([] {}, [] { throw std::runtime_error("second"); }), std::runtime_error);
  EXPECT_THROW(runner.run([] { throw std::logic_error("first"); }, [] {}), std::logic_error);
  int n = 0;
  runner.run([&] { ++n; }, [&] { ++n; }); // still usable
  EXPECT_EQ(n, 2);
}

TEST(NavigationWarm, SplitDrrGivesTheWholeImagesCost) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(5);
  cv::Mat mask(fixed.size(), CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(40, 100, 60, 30)) = 0; // a masked block across the two halves' seam
  TaskPairRunner runner;
  const FluoroCTRegistrationOptions o;
  for (const cv::Mat& m : {cv::Mat(), mask}) {
    const RegistrationLevel whole(fixed, v.vols, o.fineLevel, o.fineRadius, o.fineWeighting, m, 1);
    const RegistrationLevel split(fixed, v.vols, o.fineLevel, o.fineRadius, o.fineWeighting, m, 1, pairOf(runner));
    for (const Vec6& d : {Vec6::Zero().eval(), (Vec6() << 0.02, -0.01, 0.03, 2, -1, 4).finished()}) {
      cv::Mat a, b;
      const Mat4 pose = v.moved(d);
      const double ca = whole.cost(pose, a, 1), cb = split.cost(pose, b, 1);
      ASSERT_EQ(a.size(), b.size());
      double maxA = 0;
      cv::minMaxLoc(a, nullptr, &maxA);
      EXPECT_GT(maxA, 0);
      EXPECT_LE(cv::norm(a, b, cv::NORM_INF), 1e-5 * maxA) << "the halves make up the whole DRR";
      EXPECT_NEAR(ca, cb, 1e-6 * std::abs(ca));
    }
  }
}

TEST(NavigationWarm, FineStageThroughTheSplitIsTheSameRegistration) {
  const test::SmallTorso& v = torso();
  const cv::Mat fixed = v.fixed(9);
  const Mat4 start = v.moved((Vec6() << 0.01, -0.015, 0.01, 1.5, -1, 2).finished());
  FluoroCTRegistrationOptions o;
  o.runCoarse = false;
  o.threads = 1;
  const FluoroCTRegistrationResult a = registerFluoroToCT(fixed, v.vols, v.ct.center(), start, o);
  TaskPairRunner runner;
  o.fineCastPair = pairOf(runner);
  const FluoroCTRegistrationResult b = registerFluoroToCT(fixed, v.vols, v.ct.center(), start, o);
  EXPECT_NEAR(a.cost, b.cost, 1e-6 * std::abs(a.cost));
  EXPECT_LT((a.patientToSource - b.patientToSource).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_NEAR(double(a.fineEvaluations), double(b.fineEvaluations), 2.0);
  EXPECT_LT(v.mpd(b.patientToSource), v.mpd(start)) << "it registered";
}

// Progress reports and cancellation of the registration (registerFluoroToCT, registerCase,
// runRegistrationStudy). Cancellation is checked by what it must bound, not by the clock:
// after the request at most the generation (or BOBYQA evaluation, or grid batch) in flight
// and the one being reported finish; the wall latency is printed as a figure.
#include "Case/RegistrationStatus.h"
#include "Core/SignalCancellation.h"
#include "Evaluation/RegistrationStudy.h"
#include "Optimization/CmaEs.h"
#include "Registration/CaseRegistration.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/RegistrationStages.h"
#include "TestRegistrationSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace mtfn {
namespace {

using Clock = std::chrono::steady_clock;

const test::SmallTorso& small() {
  static const test::SmallTorso t;
  return t;
}
/// The same torso seen by the paper's detector: the coarse level's DRRs are 127^2 px, as in
/// a real case.
const test::SmallTorso& paperSized() {
  static const test::SmallTorso t(true);
  return t;
}

Mat4 offsetStart(const test::SmallTorso& v) {
  Vec6 d;
  d << 1.5 * M_PI / 180, -1 * M_PI / 180, 1 * M_PI / 180, 6, 8, 3;
  return v.moved(d);
}

struct Recorded {
  std::vector<ProgressUpdate> updates;
  std::vector<std::string> stages; ///< copies: the names are views
};

// Reports arrive with the fraction in [0, 1] never decreasing (1 at the end), the stages in
// order, the evaluations never decreasing and the best cost never increasing within a stage;
// reporting leaves the result bit-identical.
TEST(RegistrationProgress, ReportsInOrderAndMonotone) {
  const test::SmallTorso& v = small();
  const cv::Mat fixed = v.fixed(31);
  const Mat4 init = offsetStart(v);
  FluoroCTRegistrationOptions o;
  o.searchHalfWidthMm = Vec2(10, 10);
  Recorded rec;
  RunControl control;
  control.progress = [&](const ProgressUpdate& u) {
    rec.updates.push_back(u);
    rec.stages.emplace_back(u.stage);
  };
  const FluoroCTRegistrationResult reported = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o, control);
  const FluoroCTRegistrationResult plain = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o);
  EXPECT_EQ(reported.patientToSource, plain.patientToSource);
  EXPECT_EQ(reported.evaluations(), plain.evaluations());

  ASSERT_FALSE(rec.updates.empty());
  std::vector<std::string> order;
  for (size_t k = 0; k < rec.updates.size(); ++k) {
    const ProgressUpdate& u = rec.updates[k];
    EXPECT_GE(u.fraction, 0);
    EXPECT_LE(u.fraction, 1);
    if (order.empty() || order.back() != rec.stages[k]) {
      order.push_back(rec.stages[k]);
      continue;
    }
    const ProgressUpdate& p = rec.updates[k - 1];
    EXPECT_GE(u.fraction, p.fraction) << k;
    EXPECT_GE(u.evaluations, p.evaluations) << k;
    if (!std::isnan(p.bestCost)) { EXPECT_LE(u.bestCost, p.bestCost) << k; }
  }
  for (size_t k = 1; k < rec.updates.size(); ++k) EXPECT_GE(rec.updates[k].fraction, rec.updates[k - 1].fraction);
  EXPECT_EQ(order, (std::vector<std::string>{"translation search", "coarse", "fine"}));
  EXPECT_DOUBLE_EQ(rec.updates.back().fraction, 1.0);
  EXPECT_EQ(rec.updates.back().evaluations, plain.fineEvaluations);
  EXPECT_EQ(rec.updates.back().bestCost, plain.cost);
  // Each CMA-ES generation reports: at least one report per 14 coarse evaluations.
  long coarseReports = 0;
  for (const std::string& s : rec.stages) coarseReports += s == "coarse";
  EXPECT_GE(coarseReports, (plain.coarseEvaluations - plain.searchEvaluations) / o.populationSize);
}

// Cancel from another thread while CMA-ES runs, on the paper's 1017^2 px detector. The
// watcher cancels once the coarse stage has reported 5 generations; after that at most the
// generation in flight when it read the count and the next one may finish (2 lambda). The
// coarse stage is made long (tolX tiny) so it cannot end on its own before the request.
TEST(RegistrationProgress, CancelMidCmaEsFromAnotherThread) {
  const test::SmallTorso& v = paperSized();
  const cv::Mat fixed = v.fixed(32);
  FluoroCTRegistrationOptions o;
  o.coarseTolX = 1e-9;
  o.coarseMaxEvaluations = 20000;
  std::atomic<long> coarseEvaluations{0};
  std::atomic<bool> finished{false};
  RunControl control;
  control.progress = [&](const ProgressUpdate& u) {
    if (u.stage == stage_names::coarse) coarseEvaluations = u.evaluations;
  };
  long seenAtRequest = -1;
  Clock::time_point requested;
  std::thread watcher([&] {
    while (!finished && coarseEvaluations < 5 * o.populationSize)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (finished) return;
    seenAtRequest = coarseEvaluations;
    requested = Clock::now();
    control.cancel.cancel();
  });
  const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), offsetStart(v), o, control);
  const auto returned = Clock::now();
  finished = true;
  watcher.join();
  ASSERT_GE(seenAtRequest, 0) << "the registration ended before the request";
  const long after = r.coarseEvaluations - seenAtRequest;
  std::cout << "cancelled mid-CMA-ES: " << seenAtRequest << " evaluations reported at the request, " << after
            << " more after it; returned " << std::chrono::duration<double, std::milli>(returned - requested).count()
            << " ms after the request (figure, not checked)\n";
  EXPECT_TRUE(r.cancelled);
  EXPECT_GE(after, 0);
  EXPECT_LE(after, 2 * o.populationSize);
  EXPECT_EQ(r.fineEvaluations, 0);
  EXPECT_EQ(r.patientToSource, offsetStart(v)); // no half-done pose passed off as a result
}

/// Cancels from another thread once `ready` says so, while the registration waits in its
/// progress callback: the request lands at a known evaluation count.
class HandshakeCancel {
public:
  explicit HandshakeCancel(std::function<bool(const ProgressUpdate&)> ready) : ready_(std::move(ready)) {
    control.progress = [this](const ProgressUpdate& u) {
      if (requested_ || !ready_(u)) return;
      at = u.evaluations;
      std::unique_lock<std::mutex> lock(m_);
      asked_ = true;
      cv_.notify_all();
      cv_.wait(lock, [this] { return requested_; });
    };
    thread_ = std::thread([this] {
      std::unique_lock<std::mutex> lock(m_);
      cv_.wait(lock, [this] { return asked_ || done_; });
      if (done_) return;
      control.cancel.cancel();
      requested_ = true;
      cv_.notify_all();
    });
  }
  ~HandshakeCancel() {
    {
      std::lock_guard<std::mutex> lock(m_);
      done_ = true;
      cv_.notify_all();
    }
    thread_.join();
  }
  RunControl control;
  long at = -1; ///< the evaluations reported when the request was made

private:
  std::function<bool(const ProgressUpdate&)> ready_;
  std::mutex m_;
  std::condition_variable cv_;
  bool asked_ = false, requested_ = false, done_ = false;
  std::thread thread_;
};

// Cancelled during BOBYQA: the fine stage stops at the evaluation that reported the request
// (at most one more in flight).
TEST(RegistrationProgress, CancelDuringTheFineStage) {
  const test::SmallTorso& v = small();
  const cv::Mat fixed = v.fixed(33);
  HandshakeCancel h([](const ProgressUpdate& u) { return u.stage == stage_names::fine && u.evaluations >= 15; });
  const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), offsetStart(v), {}, h.control);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(h.at, 15);
  EXPECT_GE(r.fineEvaluations, 15);
  EXPECT_LE(r.fineEvaluations, 15 + 1);
  EXPECT_EQ(r.patientToSource, offsetStart(v));
}

// Cancelled during stage 0's grid: it stops after the batch that reported the request (at
// most one batch of 16 more), and no CMA-ES runs.
TEST(RegistrationProgress, CancelDuringTheTranslationSearch) {
  const test::SmallTorso& v = small();
  const cv::Mat fixed = v.fixed(34);
  FluoroCTRegistrationOptions o;
  o.searchHalfWidthMm = Vec2(20, 35); // 135 grid points
  HandshakeCancel h(
      [](const ProgressUpdate& u) { return u.stage == stage_names::translationSearch && u.evaluations >= 32; });
  const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), offsetStart(v), o, h.control);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(h.at, 32);
  EXPECT_GE(r.searchEvaluations, 32);
  EXPECT_LE(r.searchEvaluations, 32 + 16);
  EXPECT_EQ(r.coarseEvaluations, r.searchEvaluations);
  EXPECT_EQ(r.fineEvaluations, 0);
}

// A token cancelled before the call: nothing is evaluated. registerCase says "cancelled",
// with no pose, cost or evaluations, whether cancelled before or during the registration.
TEST(RegistrationProgress, CancelledCaseRegistrationHasNoResult) {
  const test::SmallTorso& v = small();
  const cv::Mat fixed = v.fixed(35);
  RunControl before;
  before.cancel.cancel();
  const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), offsetStart(v), {}, before);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(r.evaluations(), 0);

  CaseImage image;
  image.fluoroLineIntegral = fixed;
  image.carm.width = v.cam.width();
  image.carm.height = v.cam.height();
  image.carm.pixelSpacing = v.cam.pixelSpacing();
  image.carm.sid = v.cam.sid();
  image.initPatientToFG = offsetStart(v); // with T_FG^Source = I given: the start
  CaseRegistrationOptions co;
  co.givenFGToSource = Mat4::Identity();
  co.maskFrame = false;
  const CaseRegistrationReport done = registerCase(image, &v.vols, v.ct.center(), co);
  ASSERT_TRUE(done.result.PatientToSource);
  EXPECT_NE(done.result.status, RegistrationStatus::Cancelled);

  const CaseRegistrationReport a = registerCase(image, &v.vols, v.ct.center(), co, before);
  HandshakeCancel h([](const ProgressUpdate& u) { return u.stage == stage_names::coarse && u.evaluations >= 28; });
  const CaseRegistrationReport b = registerCase(image, &v.vols, v.ct.center(), co, h.control);
  for (const CaseRegistrationReport* rep : {&a, &b}) {
    EXPECT_EQ(rep->result.status, RegistrationStatus::Cancelled);
    EXPECT_FALSE(rep->result.PatientToSource);
    EXPECT_FALSE(rep->result.similarityCost);
    EXPECT_FALSE(rep->result.evaluations);
    EXPECT_FALSE(rep->intensity);
    EXPECT_THROW(correctionFromResult(rep->result), InputError);
  }
  EXPECT_EQ(parseStatus("cancelled"), RegistrationStatus::Cancelled);
  EXPECT_THROW(parseStatus("done"), InputError);
}

// The study: cancelled during its second case's registration, it reports the first case's
// row and no other, and says it was cancelled; its progress is monotone over the study.
TEST(RegistrationProgress, CancelledStudyReportsOnlyFinishedRows) {
  const test::SmallTorso& v = small();
  std::vector<StudyCase> cases(3);
  for (size_t k = 0; k < cases.size(); ++k) {
    StudyCase& c = cases[k];
    c.experiment = "angles";
    c.ct = "small torso";
    c.scenario.primaryDeg = 5.0 * double(k);
    c.scenario.initErrorMm = 4;
    c.scenario.initErrorDeg = 2;
    c.frame = false;
    c.detector = {256, 256, 1.16};
  }
  StudyOptions o;
  o.simulation.includeFrame = false;
  o.methods = {RegistrationMethod::Ours};
  std::vector<StudyRow> rows;
  StudyCallbacks cb;
  cb.row = [&](const StudyRow& r) { rows.push_back(r); };
  std::vector<double> fractions;
  HandshakeCancel h([&](const ProgressUpdate& u) {
    fractions.push_back(u.fraction);
    return rows.size() == 1 && u.stage == stage_names::fine;
  });
  const StudyOutcome out = runRegistrationStudy(v.ct, FrameDefinition{}, cases, o, cb, h.control);
  EXPECT_TRUE(out.cancelled);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].c.key(), cases[0].key());
  EXPECT_TRUE(rows[0].mPD);
  for (size_t k = 1; k < fractions.size(); ++k) EXPECT_GE(fractions[k], fractions[k - 1]) << k;
  ASSERT_FALSE(fractions.empty());
  EXPECT_GT(fractions.back(), 1.0 / 3); // into the second of three cases
  EXPECT_LT(fractions.back(), 2.0 / 3);
}

// SIGINT inside a ScopedSignalCancellation cancels the token instead of ending the process;
// outside it, the handler before is back.
TEST(RegistrationProgress, SignalCancelsTheToken) {
  CancellationToken token;
  const auto previous = std::signal(SIGINT, SIG_DFL);
  std::signal(SIGINT, previous);
  {
    const ScopedSignalCancellation guard(token);
    EXPECT_THROW({ ScopedSignalCancellation second{CancellationToken()}; }, std::logic_error); // one at a time
    EXPECT_FALSE(token.cancelled());
    EXPECT_LT(guard.secondsSinceSignal(), 0);
    std::raise(SIGINT);
    EXPECT_TRUE(token.cancelled());
    EXPECT_GE(guard.secondsSinceSignal(), 0);
  }
  EXPECT_EQ(std::signal(SIGINT, previous), previous); // the handler before was restored
}

} // namespace
} // namespace mtfn

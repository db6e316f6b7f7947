// mtfn simulate-session: the recorded session a replay serves. Oracles: the needle tip
// recomputed from the file's NeedleToTracker through the truth's TrackerToFG and
// PatientToFG lies on the planned line at the planned time; every monitor frame is the
// last shot's case image (read from the shot's own fluoro.png) through the monitor's gamma.
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/PlusSequence.h"
#include "IO/PlusSequenceImages.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

using namespace mtfn;

namespace {

Mat4 matrixOf(const nlohmann::json& j) {
  Mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = j.at(r).at(c).get<double>();
  return m;
}

Vec3 vecOf(const nlohmann::json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

} // namespace

TEST(IGTLSession, SimulatedSessionMatchesItsTruthAndItsShots) {
  test::TempDir dir;
  const std::string ct = dir.file("torso.nrrd");
  auto r = test::runCli("phantom torso --size 60 46 120 --spacing 5 5 3.4 --out '" + ct + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string out = dir.file("session");
  r = test::runCli(
      "simulate-session --ct '" + ct + "' --out '" + out +
      "' --size 96 --pixel-spacing 3 --duration 3 --shots 0 1.5 --shot-primary 0 15 --insert-start 0.5 --insert-end 2.5");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json truth = nlohmann::json::parse(test::readFileBytes(out + "/session.json"));
  EXPECT_EQ(truth["format"], "mtfn-session/1");
  const Mat4 trackerToFG = matrixOf(truth["TrackerToFG"]), patientToFG = matrixOf(truth["PatientToFG"]);
  const Vec3 entry = vecOf(truth["needle"]["entry_ct_mm"]), target = vecOf(truth["needle"]["target_ct_mm"]);
  const double t0 = truth["first_timestamp"];

  const PlusSequence seq = readPlusSequence(out + "/session.igs.mha");
  ASSERT_EQ(seq.frameCount, 120);
  const auto& needle = seq.transforms.at("NeedleToTracker");
  EXPECT_EQ(needle.validCount(), 120u);
  double worst = 0;
  for (int f = 0; f < seq.frameCount; ++f) {
    const double t = seq.timestamps[size_t(f)] - t0;
    const double s = std::clamp((t - 0.5) / 2.0, 0.0, 1.0);
    const Vec3 planned = entry + s * (target - entry);
    const Mat4 needleToPatient = invertRigid(patientToFG) * trackerToFG * needle.matrices[size_t(f)];
    worst = std::max(worst, (needleToPatient.topRightCorner<3, 1>() - planned).norm());
    // The needle's -z axis points from the entry to the target.
    EXPECT_LT((-needleToPatient.block<3, 1>(0, 2) - (target - entry).normalized()).norm(), 1e-9);
  }
  EXPECT_LT(worst, 1e-6) << "tip off the planned path (mm)";

  // The shots: each case's truth agrees with the session's patient pose.
  ASSERT_EQ(truth["shots"].size(), 2u);
  std::vector<cv::Mat> monitors;
  for (int k = 0; k < 2; ++k) {
    const std::string shot = out + "/shot_" + std::to_string(k);
    const CaseTruth ct2 = readTruth(shot + "/truth.json");
    EXPECT_LT((invertRigid(ct2.FGToSource) * ct2.PatientToSource - patientToFG).cwiseAbs().maxCoeff(), 1e-9);
    const double gamma = truth["monitor"]["gamma"];
    cv::Mat counts = readImage(shot + "/fluoro.png"), m(counts.size(), CV_8UC1);
    for (int y = 0; y < counts.rows; ++y)
      for (int x = 0; x < counts.cols; ++x)
        m.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(255.0 * std::pow(counts.at<float>(y, x) / 2000.0, gamma));
    monitors.push_back(m);
  }
  EXPECT_GT(cv::norm(monitors[0], monitors[1], cv::NORM_L1), 0.0) << "the two shots (0 and 15 degrees) look the same";
  PlusImageReader images(out + "/session.igs.mha");
  ASSERT_EQ(images.layout().width, 96);
  cv::Mat frame;
  int shown = 0;
  for (int f = 0; images.next(frame); ++f) {
    const bool monitorTick = f % 4 == 0; // 40 Hz tracker, 10 fps monitor
    EXPECT_EQ(images.layout().frameValid[size_t(f)], monitorTick) << f;
    if (!monitorTick) continue;
    const cv::Mat& expected = monitors[f < 60 ? 0 : 1];                       // shot 1 at 1.5 s = frame 60
    EXPECT_LE(cv::norm(frame, expected, cv::NORM_INF), 1.0) << "frame " << f; // float vs double rounding
    ++shown;
  }
  EXPECT_EQ(shown, 30);
}

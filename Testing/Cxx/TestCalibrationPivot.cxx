// Pivot calibration: exact recovery, error level under noise, refusal of recordings that
// cannot locate the tip, outlier rejection.
#include "Calibration/PivotCalibration.h"
#include "Core/Error.h"
#include "IO/PlusSequence.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace mtfn;

namespace {

constexpr double kDeg = M_PI / 180;

struct PivotData {
  std::vector<Mat4> poses;         // T_Tool^MT
  Vec3 tip{12.5, -3.0, 160.0};     // tool frame, a stylus ~16 cm long
  Vec3 pivot{40.0, -25.0, -180.0}; // tracker frame
};

/// Tool rotated about its tip by up to `tiltDeg` about two axes and `spinDeg` about the
/// shaft, translation noise `sigma` per axis (mm).
PivotData makePivot(int n, double tiltDeg, double spinDeg, double sigma, unsigned seed) {
  PivotData d;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-tiltDeg * kDeg, tiltDeg * kDeg), spin(-spinDeg * kDeg, spinDeg * kDeg);
  std::normal_distribution<double> noise(0, sigma);
  const Mat3 R0 = rotationFromEulerXYZ(Vec3(0.3, -0.5, 1.1));
  for (int k = 0; k < n; ++k) {
    const Mat3 R = R0 * rotationFromVector(Vec3(tilt(rng), tilt(rng), spin(rng)));
    const Vec3 t = d.pivot - R * d.tip + Vec3(noise(rng), noise(rng), noise(rng));
    d.poses.push_back(makeRigid(R, t));
  }
  return d;
}

} // namespace

TEST(CalibrationPivot, ExactOnNoiseFreeData) {
  const PivotData d = makePivot(60, 30, 20, 0.0, 1);
  const PivotCalibrationResult r = calibratePivot(d.poses);
  EXPECT_LT((r.tipInTool - d.tip).norm(), 1e-9);
  EXPECT_LT((r.pivotInTracker - d.pivot).norm(), 1e-9);
  EXPECT_LT(r.rmsErrorMm, 1e-9);
  EXPECT_TRUE(r.outliers.empty());
  EXPECT_EQ(r.posesUsed, 60);
  EXPECT_GT(r.rotationSpreadDeg, 30);
  // The tip frame: translation r, +z along r, a rotation.
  EXPECT_LT((r.tipToTool.topRightCorner<3, 1>() - d.tip).norm(), 1e-9);
  EXPECT_LT((r.tipToTool.block<3, 1>(0, 2) - d.tip.normalized()).norm(), 1e-9);
  EXPECT_TRUE(isRigid(r.tipToTool, 1e-9));
}

// With translation noise sigma per axis, each pose's tip lands sigma*sqrt(3) (RMS) from the
// pivot, less the 6 fitted parameters: RMS = sigma sqrt(3 - 6/N).
TEST(CalibrationPivot, ErrorMatchesTheNoiseLevel) {
  const double sigma = 0.3;
  for (bool removeOutliers : {false, true}) {
    const PivotData d = makePivot(400, 25, 15, sigma, 2);
    PivotCalibrationOptions o;
    o.removeOutliers = removeOutliers;
    const PivotCalibrationResult r = calibratePivot(d.poses, o);
    const double expected = sigma * std::sqrt(3.0 - 6.0 / 400);
    EXPECT_NEAR(r.rmsErrorMm / expected, 1.0, 0.05) << "rms " << r.rmsErrorMm << " removeOutliers " << removeOutliers;
    EXPECT_LT((r.tipInTool - d.tip).norm(), 0.5);
    EXPECT_LT((r.pivotInTracker - d.pivot).norm(), 0.3);
    EXPECT_TRUE(r.outliers.empty()); // Gaussian noise has no outliers
  }
}

TEST(CalibrationPivot, RefusesAPureTranslation) {
  PivotData d = makePivot(50, 0, 0, 0.0, 3);
  // Slide the tool without rotating it: the tip cannot be told from any other tool point.
  for (size_t k = 0; k < d.poses.size(); ++k) d.poses[k].topRightCorner<3, 1>() += Vec3(k * 0.5, -k * 0.2, k * 0.1);
  try {
    calibratePivot(d.poses);
    FAIL() << "a pure translation was accepted";
  } catch (const ProcessingError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not pivoted enough"), std::string::npos) << m;
    EXPECT_NE(m.find("span 0.00 deg"), std::string::npos) << m; // the spread is reported
  }
  // Too little rotation (5 deg) is refused as well, with its spread.
  try {
    calibratePivot(makePivot(50, 2, 1, 0.0, 4).poses);
    FAIL() << "a 5 degree recording was accepted";
  } catch (const ProcessingError& e) { EXPECT_NE(std::string(e.what()).find("deg"), std::string::npos); }
}

TEST(CalibrationPivot, RefusesRotationAboutOneAxis) {
  // Large tilts, but only about the tool's x axis: the tip is unobservable along x.
  PivotData d;
  for (int k = 0; k < 40; ++k) {
    const Mat3 R = rotationFromVector(Vec3((k - 20) * 2 * kDeg, 0, 0));
    d.poses.push_back(makeRigid(R, d.pivot - R * d.tip));
  }
  try {
    calibratePivot(d.poses);
    FAIL() << "rotation about a single axis was accepted";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("one axis"), std::string::npos) << e.what();
  }
}

TEST(CalibrationPivot, RejectsOutlierPosesAndReportsThem) {
  PivotData d = makePivot(200, 25, 15, 0.2, 5);
  std::vector<int> corrupted;
  for (int k = 7; k < 200; k += 20) { // 10 poses (5%): the tip slipped 8 mm
    d.poses[k].topRightCorner<3, 1>() += Vec3(8, -3, 2);
    corrupted.push_back(k);
  }
  const PivotCalibrationResult r = calibratePivot(d.poses);
  // Exactly the slipped poses go: the 3 RMS floor keeps the tail of the Gaussian noise.
  EXPECT_EQ(r.outliers, corrupted);
  EXPECT_LT((r.tipInTool - d.tip).norm(), 0.5);
  EXPECT_LT(r.rmsErrorMm, 0.5);
  PivotCalibrationOptions keepAll;
  keepAll.removeOutliers = false;
  const PivotCalibrationResult all = calibratePivot(d.poses, keepAll);
  EXPECT_TRUE(all.outliers.empty());
  EXPECT_GT(all.rmsErrorMm, 3 * r.rmsErrorMm);

  // When much of the recording is off (the tip wandered), refuse rather than guess.
  PivotData w = makePivot(100, 25, 15, 0.2, 6);
  for (int k = 0; k < 35; ++k) w.poses[k].topRightCorner<3, 1>() += Vec3(0.6 * k, 0, 0);
  EXPECT_THROW(calibratePivot(w.poses), ProcessingError);
  PivotCalibrationOptions keep = keepAll;
  EXPECT_THROW(calibratePivot(w.poses, keep), ProcessingError); // RMS above 2 mm
  keep.maxRmsErrorMm = 100;
  EXPECT_NO_THROW(calibratePivot(w.poses, keep));
}

TEST(CalibrationPivot, RefusesTooFewOrNonRigidPoses) {
  const PivotData d = makePivot(9, 30, 10, 0.0, 7);
  EXPECT_THROW(calibratePivot(d.poses), InputError);
  PivotData e = makePivot(20, 30, 10, 0.0, 8);
  e.poses[4](0, 0) *= 1.5;
  try {
    calibratePivot(e.poses);
    FAIL();
  } catch (const InputError& x) { EXPECT_NE(std::string(x.what()).find("pose 4"), std::string::npos) << x.what(); }
}

TEST(CalibrationPivot, TipFrameConvention) {
  // +z from the tool origin toward the tip; x from the tool's x unless r is near x.
  for (const Vec3& r : {Vec3(0, 0, 150), Vec3(150, 1, 0), Vec3(-3, 80, -20)}) {
    const Mat4 T = tipFrameFromOffset(r);
    EXPECT_TRUE(isRigid(T, 1e-12));
    EXPECT_LT((T.block<3, 1>(0, 2) - r.normalized()).norm(), 1e-12);
    EXPECT_LT((T.topRightCorner<3, 1>() - r).norm(), 1e-12);
  }
  EXPECT_LT((tipFrameFromOffset(Vec3(0, 0, 150)).block<3, 1>(0, 0) - Vec3::UnitX()).norm(), 1e-12);
  EXPECT_TRUE(tipFrameFromOffset(Vec3::Zero()).isIdentity());
}

// A real tracker recording that is not a pivoting (a stylus touching eight landmarks):
// its tool poses share no fixed point, which the calibration must say instead of
// returning a tip.
TEST(CalibrationPivot, RefusesARealRecordingThatIsNotAPivot) {
  MTFN_REQUIRE_SHARED(path, "plus/EightLandmarkPointsTracked.igs.mha");
  const PlusSequence s = readPlusSequence(path);
  try {
    calibratePivot(s.validPoses("StylusToTracker"));
    FAIL() << "a landmark recording was accepted as a pivot calibration";
  } catch (const ProcessingError& e) {
    EXPECT_NE(std::string(e.what()).find("RMS error"), std::string::npos) << e.what();
  }
}

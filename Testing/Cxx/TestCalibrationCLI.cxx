// mtfn calibrate-pivot and mtfn calibrate-tracker end to end: files in, calibration files
// out, exit codes 1/2/3 for usage errors, bad input and failed fits (Docs/Formats.md).
#include "IO/CalibrationFiles.h"
#include "IO/PoseCsv.h"
#include "IO/VolumeIO.h"
#include "TestCalibrationSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <memory>
#include <random>

using namespace mtfn;
using test::runCli;

namespace {

constexpr double kDeg = M_PI / 180;

/// A pivoting recording with 2 INVALID frames; tip (3, -2, 145) in the stylus frame.
PlusSequence pivotRecording(const Vec3& tip, const Vec3& pivot, bool rotate = true) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> a(-25 * kDeg, 25 * kDeg);
  PlusSequence s;
  PlusTransformTrack stylus, reference;
  for (int k = 0; k < 120; ++k) {
    const Mat3 R = rotate ? rotationFromVector(Vec3(a(rng), a(rng), 0.5 * a(rng))) : Mat3::Identity();
    const Vec3 t = rotate ? Vec3(pivot - R * tip) : Vec3(pivot - tip + Vec3(0.3 * k, 0, 0));
    const bool invalid = k == 30 || k == 31;
    stylus.matrices.push_back(invalid ? Mat4::Zero() : makeRigid(R, t));
    stylus.status.push_back(invalid ? "MISSING" : "OK");
    reference.matrices.push_back(makeTranslation(Vec3(0, 0, -300)));
    reference.status.push_back("OK");
    s.timestamps.push_back(100 + k / 15.0);
  }
  s.frameCount = 120;
  s.transforms["StylusToTracker"] = stylus;
  s.transforms["ReferenceToTracker"] = reference;
  return s;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

/// The calibration CT (pyramid on frame, CT in a known pose) written once for the suite.
class CalibrationCLI : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<test::TempDir>();
    const FrameDefinition frame = test::projectFrame();
    const PyramidDefinition pyramid = test::projectPyramid();
    const FrameDefinition f = test::moved(frame, fgToCT());
    VolumeF ct =
        generatePyramidPhantom(test::moved(pyramid, fgToCT()), &f, test::cubeGrid(0.75, 150, Mat3::Identity(), 120));
    for (float& v : ct.voxels) v = std::nearbyint(v); // integer HU, as a scanner writes
    writeVolume(ct, ctPath(), VoxelType::Int16);
    std::vector<PyramidDefinition::Sphere> s = pyramid.spheres;
    std::sort(s.begin(), s.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    for (const auto& x : s) spheresFG_.push_back(x.center);
  }
  static void TearDownTestSuite() { dir_.reset(); }
  static Mat4 fgToCT() { return makeRigid(rotationFromEulerXYZ(Vec3(0.02, -0.04, 1.2)), Vec3(4, 6, -3)); }
  static Mat4 trackerToFG() { return makeRigid(rotationFromEulerXYZ(Vec3(0.7, -0.2, -1.9)), Vec3(60, -120, 310)); }
  static std::string ctPath() { return dir_->file("pyramid_ct.nrrd"); }
  static std::string file(const std::string& name) { return dir_->file(name); }
  /// Stylus tips in MT, ascending sphere id.
  static std::vector<Vec3> tipsMT(double sigma, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0, sigma);
    std::vector<Vec3> p;
    for (const Vec3& x : spheresFG_)
      p.push_back(transformPoint(invertRigid(trackerToFG()), x) + Vec3(n(rng), n(rng), n(rng)));
    return p;
  }
  static std::unique_ptr<test::TempDir> dir_;
  static std::vector<Vec3> spheresFG_;
};
std::unique_ptr<test::TempDir> CalibrationCLI::dir_;
std::vector<Vec3> CalibrationCLI::spheresFG_;

} // namespace

TEST(CalibrationCLIPivot, PlusRecordingToTipFile) {
  test::TempDir tmp;
  const Vec3 tip(3, -2, 145), pivot(20, 30, -200);
  writePlusSequence(pivotRecording(tip, pivot), tmp.file("pivot.igs.mha"));
  const auto r = runCli("calibrate-pivot --input " + q(tmp.file("pivot.igs.mha")) + " --tool StylusToTracker --out " +
                        q(tmp.file("StylusTipToStylus.json")) + " --json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out); // stdout holds only the JSON line
  EXPECT_EQ(j["name"], "StylusTipToStylus");
  EXPECT_NEAR(j["tip_mm"][2].get<double>(), 145, 1e-6);
  EXPECT_NEAR(j["pivot_point_tracker_mm"][0].get<double>(), 20, 1e-6);
  EXPECT_LT(j["rms_error_mm"].get<double>(), 1e-6);
  EXPECT_EQ(j["n_skipped_invalid"], 2);
  EXPECT_EQ(j["n_poses"], 118);
  EXPECT_NE(r.err.find("skipped 2 frames"), std::string::npos) << r.err;
  const ToolCalibrationRecord rec = readToolCalibration(tmp.file("StylusTipToStylus.json"));
  EXPECT_EQ(rec.name, "StylusTipToStylus");
  EXPECT_LT((rec.tipToTool.topRightCorner<3, 1>() - tip).norm(), 1e-6);
  EXPECT_EQ(rec.skippedInvalid, 2);
}

TEST(CalibrationCLIPivot, CsvInputAndReadableOutput) {
  test::TempDir tmp;
  const PlusSequence s = pivotRecording(Vec3(0, 0, 120), Vec3(1, 2, 3));
  PoseTable t;
  t.poses = s.validPoses("StylusToTracker");
  writePoseCsv(t, tmp.file("poses.csv"));
  const auto r = runCli("calibrate-pivot --input " + q(tmp.file("poses.csv")) + " --out " + q(tmp.file("tip.json")));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("StylusTipToStylus"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" 120.000 mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RMS error"), std::string::npos) << r.out;
}

TEST(CalibrationCLIPivot, BadInputAndTooLittlePivoting) {
  test::TempDir tmp;
  // A pure translation: the tip cannot be found -> 3.
  writePlusSequence(pivotRecording(Vec3(0, 0, 100), Vec3::Zero(), false), tmp.file("slide.igs.mha"));
  auto r = runCli("calibrate-pivot --input " + q(tmp.file("slide.igs.mha")) + " --out " + q(tmp.file("o.json")));
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_NE(r.err.find("not pivoted enough"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o.json")));
  // A malformed recording -> 2, naming the file and the line.
  std::ofstream(tmp.file("bad.igs.mha")) << "DimSize = 0 0 1\nSeq_Frame0000_StylusToTrackerTransform = 1 0 0\n"
                                            "Seq_Frame0000_Timestamp = 0\nElementDataFile = LOCAL\n";
  r = runCli("calibrate-pivot --input " + q(tmp.file("bad.igs.mha")) + " --out " + q(tmp.file("o.json")));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find(tmp.file("bad.igs.mha") + ": line 2"), std::string::npos) << r.err;
  // A tool the recording does not hold, an unknown file type, a missing file -> 2.
  writePlusSequence(pivotRecording(Vec3(0, 0, 100), Vec3::Zero()), tmp.file("p.igs.mha"));
  r = runCli("calibrate-pivot --input " + q(tmp.file("p.igs.mha")) + " --tool NeedleToTracker --out " +
             q(tmp.file("o.json")));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("StylusToTracker"), std::string::npos) << r.err; // lists what is there
  r = runCli("calibrate-pivot --input " + q(tmp.file("p.txt")) + " --out " + q(tmp.file("o.json")));
  EXPECT_EQ(r.exitCode, 2);
  r = runCli("calibrate-pivot --input " + q(tmp.file("absent.csv")) + " --out " + q(tmp.file("o.json")));
  EXPECT_EQ(r.exitCode, 2);
  // Usage errors -> 1.
  EXPECT_EQ(runCli("calibrate-pivot --input " + q(tmp.file("p.igs.mha"))).exitCode, 1);
  EXPECT_EQ(runCli("calibrate-pivot --help").exitCode, 0);
}

TEST_F(CalibrationCLI, TrackerFromDigitisedPoints) {
  writeTargets(tipsMT(0.2, 41), file("tips.csv"));
  const auto r = runCli("calibrate-tracker --ct " + q(ctPath()) + " --points " + q(file("tips.csv")) + " --out " +
                        q(file("TrackerToFG.json")) + " --json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["n_points"], 13);
  EXPECT_LT(j["FRE_mm"].get<double>(), 0.5);
  EXPECT_GT(j["TRE_LOO_mm"].get<double>(), j["FRE_mm"].get<double>());
  const TrackerCalibrationRecord rec = readTrackerCalibration(file("TrackerToFG.json"));
  EXPECT_EQ(rec.points.size(), 13u);
  EXPECT_EQ(rec.inputs.at("points"), std::filesystem::absolute(file("tips.csv")).string());
  EXPECT_EQ(rec.inputs.at("ct"), std::filesystem::absolute(ctPath()).string());
  EXPECT_LT(rotationAngle(rec.trackerToFG.topLeftCorner<3, 3>().transpose() * trackerToFG().topLeftCorner<3, 3>()),
            0.5 * kDeg);
  for (const Vec3& x : spheresFG_)
    EXPECT_LT((transformPoint(rec.trackerToFG, transformPoint(invertRigid(trackerToFG()), x)) - x).norm(), 0.5);
  EXPECT_NE(r.err.find("aluminium fiducials: 19 spheres"), std::string::npos) << r.err;
  std::ifstream in(file("TrackerToFG.json"));
  const auto file = nlohmann::json::parse(in);
  EXPECT_EQ(file["format"], "mtfn-calibration/1");
  for (const char* k : {"TrackerToFG", "date", "inputs", "FRE_mm", "TRE_LOO_mm", "n_points", "points"})
    EXPECT_TRUE(file.contains(k)) << k;
}

TEST_F(CalibrationCLI, TrackerFromARecordingWithDwells) {
  const Vec3 tip(0.5, -1.0, 152.0);
  ToolCalibrationRecord t;
  t.tipToTool = makeRigid(Mat3::Identity(), tip);
  writeToolCalibration(t, file("StylusTipToStylus.json"));
  writePlusSequence(test::dwellRecording(tipsMT(0, 0), tip, 0.15, 42, true), file("rec.igs.mha"));
  const auto r = runCli("calibrate-tracker --ct " + q(ctPath()) + " --sequence " + q(file("rec.igs.mha")) + " --tip " +
                        q(file("StylusTipToStylus.json")) + " --out " + q(file("T2.json")));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("found 14 dwells"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ignored dwell 1"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("TrackerToFG"), std::string::npos);
  const TrackerCalibrationRecord rec = readTrackerCalibration(file("T2.json"));
  EXPECT_LT(rec.freMm, 0.3);
  EXPECT_EQ(rec.inputs.count("sequence"), 1u);
  const Mat3 dR = (rec.trackerToFG - trackerToFG()).topLeftCorner(3, 3);
  EXPECT_LT(dR.norm(), 3e-3);
}

TEST_F(CalibrationCLI, TrackerBadInputAndFailedFits) {
  // Wrong number of points -> 2.
  std::vector<Vec3> tips = tipsMT(0.2, 43);
  writeTargets({tips.begin(), tips.begin() + 12}, file("twelve.csv"));
  auto r = runCli("calibrate-tracker --ct " + q(ctPath()) + " --points " + q(file("twelve.csv")) + " --out " +
                  q(file("x.json")));
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("13 spheres"), std::string::npos) << r.err;
  // Points in the wrong order -> 3, naming the spheres.
  std::swap(tips[6], tips[10]);
  writeTargets(tips, file("swapped.csv"));
  r = runCli("calibrate-tracker --ct " + q(ctPath()) + " --points " + q(file("swapped.csv")) + " --out " +
             q(file("x.json")));
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_NE(r.err.find("7 (median"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("11 (median"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(file("x.json")));
  // A CT without the pyramid -> 3; a missing CT or a malformed points file -> 2.
  const FrameDefinition frame = test::projectFrame();
  writeVolume(generateFramePhantom(frame, test::cubeGrid(1.0, 130, Mat3::Identity(), 62)), file("frame_only.nrrd"));
  r = runCli("calibrate-tracker --ct " + q(file("frame_only.nrrd")) + " --points " + q(file("swapped.csv")) +
             " --out " + q(file("x.json")));
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_NE(r.err.find("pyramid spheres"), std::string::npos) << r.err;
  r = runCli("calibrate-tracker --ct " + q(file("absent.nrrd")) + " --points " + q(file("swapped.csv")) + " --out " +
             q(file("x.json")));
  EXPECT_EQ(r.exitCode, 2);
  std::ofstream(file("bad.csv")) << "x,y,z\n1,2\n";
  r = runCli("calibrate-tracker --ct " + q(ctPath()) + " --points " + q(file("bad.csv")) + " --out " +
             q(file("x.json")));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("bad.csv: line 2"), std::string::npos) << r.err;
  // Usage: both or neither point source, a recording without a tip file -> 1.
  const std::string base = "calibrate-tracker --ct " + q(ctPath()) + " --out " + q(file("x.json"));
  EXPECT_EQ(runCli(base).exitCode, 1);
  EXPECT_EQ(runCli(base + " --points a.csv --sequence b.igs.mha --tip c.json").exitCode, 1);
  EXPECT_EQ(runCli(base + " --sequence b.igs.mha").exitCode, 1);
  EXPECT_EQ(runCli("calibrate-tracker --help").exitCode, 0);
}

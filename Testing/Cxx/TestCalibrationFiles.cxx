// Tracker data files (Plus sequence metafiles, pose CSV) and the calibration JSON files:
// real recordings, round trips, and malformed input named by file and line/field.
#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/PlusSequence.h"
#include "IO/PoseCsv.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

using namespace mtfn;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) { return e.what(); }
  return "(no InputError)";
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

/// A small valid sequence: 3 frames of StylusToTracker, frame 1 INVALID.
std::string threeFrames() {
  return "ObjectType = Image\nNDims = 3\nDimSize = 0 0 3\nElementType = MET_UCHAR\n"
         "Seq_Frame0000_StylusToTrackerTransform = 1 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1\n"
         "Seq_Frame0000_StylusToTrackerTransformStatus = OK\n"
         "Seq_Frame0000_Timestamp = 1.5\n"
         "Seq_Frame0001_StylusToTrackerTransform = 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1\n"
         "Seq_Frame0001_StylusToTrackerTransformStatus = INVALID\n"
         "Seq_Frame0001_Timestamp = 1.6\n"
         "Seq_Frame0002_StylusToTrackerTransform = 0 -1 0 11 1 0 0 21 0 0 1 31 0 0 0 1\n"
         "Seq_Frame0002_StylusToTrackerTransformStatus = OK\n"
         "Seq_Frame0002_Timestamp = 1.7\n"
         "ElementDataFile = LOCAL\n";
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

} // namespace

TEST(CalibrationFiles, ReadsTheRealPlusRecording) {
  MTFN_REQUIRE_SHARED(path, "plus/EightLandmarkPointsTracked.igs.mha");
  const PlusSequence s = readPlusSequence(path);
  EXPECT_EQ(s.frameCount, 1000);
  ASSERT_EQ(s.transforms.size(), 2u);
  ASSERT_TRUE(s.transforms.count("ReferenceToTracker"));
  ASSERT_TRUE(s.transforms.count("StylusToTracker"));
  const PlusTransformTrack& stylus = s.transforms.at("StylusToTracker");
  EXPECT_EQ(stylus.validCount(), 1000u); // every tracker status in this file is OK
  // Frame 0 as printed in the file.
  EXPECT_DOUBLE_EQ(stylus.matrices[0](0, 0), 0.6839311099507384);
  EXPECT_DOUBLE_EQ(stylus.matrices[0](0, 3), 315.55283203125);
  EXPECT_DOUBLE_EQ(stylus.matrices[0](2, 3), -36.05361328125);
  EXPECT_DOUBLE_EQ(s.transforms.at("ReferenceToTracker").matrices[0](1, 3), -154.7068359375);
  EXPECT_DOUBLE_EQ(s.timestamps[0], 280.4611428572264);
  // 15 Hz, increasing.
  for (int f = 1; f < s.frameCount; ++f) ASSERT_GT(s.timestamps[f], s.timestamps[f - 1]);
  EXPECT_NEAR((s.timestamps.back() - s.timestamps.front()) / 999, 1.0 / 15, 0.01);
  int skipped = -1;
  std::vector<double> times;
  EXPECT_EQ(s.validPoses("StylusToTracker", &times, &skipped).size(), 1000u);
  EXPECT_EQ(skipped, 0);
  EXPECT_EQ(times.size(), 1000u);
  EXPECT_THROW(s.validPoses("NeedleToTracker"), InputError);
}

TEST(CalibrationFiles, StopsAtTheImageData) {
  // A compressed video recording: the header is read, the zlib data after ElementDataFile
  // is not; a transform without a status field is OK (Plus's convention).
  MTFN_REQUIRE_SHARED(path, "plus/SyntheticVideoBuffer20.igs.mha");
  const PlusSequence s = readPlusSequence(path);
  EXPECT_EQ(s.frameCount, 20);
  ASSERT_TRUE(s.transforms.count("ToolToTracker"));
  EXPECT_EQ(s.transforms.at("ToolToTracker").validCount(), 20u);
  EXPECT_DOUBLE_EQ(s.timestamps[3], 2.0);
}

TEST(CalibrationFiles, SyntheticSequenceAndInvalidFrames) {
  test::TempDir tmp;
  static const char kBinary[] = "\x78\x9c\x00\xff binary image data"; // with a NUL inside: sized, not a C string
  write(tmp.file("a.igs.mha"), threeFrames() + std::string(kBinary, sizeof kBinary - 1));
  const PlusSequence s = readPlusSequence(tmp.file("a.igs.mha"));
  EXPECT_EQ(s.frameCount, 3);
  int skipped = 0;
  std::vector<double> times;
  const auto poses = s.validPoses("StylusToTracker", &times, &skipped);
  EXPECT_EQ(poses.size(), 2u);
  EXPECT_EQ(skipped, 1);
  EXPECT_EQ(times, (std::vector<double>{1.5, 1.7}));
  EXPECT_EQ(poses[1](1, 0), 1.0);
  EXPECT_EQ(s.transforms.at("StylusToTracker").status[1], "INVALID");

  // Round trip through the writer.
  writePlusSequence(s, tmp.file("b.seq.mha"));
  const PlusSequence r = readPlusSequence(tmp.file("b.seq.mha"));
  EXPECT_EQ(r.frameCount, 3);
  EXPECT_EQ(r.timestamps, s.timestamps);
  EXPECT_EQ(r.transforms.at("StylusToTracker").status, s.transforms.at("StylusToTracker").status);
  EXPECT_EQ(r.transforms.at("StylusToTracker").matrices[2], s.transforms.at("StylusToTracker").matrices[2]);
}

TEST(CalibrationFiles, MalformedSequencesNameFileAndLine) {
  test::TempDir tmp;
  const std::string p = tmp.file("bad.igs.mha");
  auto check = [&](const std::string& text, const std::vector<std::string>& expected) {
    write(p, text);
    const std::string e = errorOf([&] { readPlusSequence(p); });
    EXPECT_NE(e.find(p), std::string::npos) << e;
    for (const auto& x : expected) EXPECT_NE(e.find(x), std::string::npos) << "expected \"" << x << "\" in: " << e;
  };
  // A 15-number matrix (line 5).
  check(replaced(threeFrames(), "0 1 0 20 0 0 1 30 0 0 0 1", "0 1 0 20 0 0 1 30 0 0 1"),
        {"line 5", "Seq_Frame0000_StylusToTrackerTransform", "15 numbers"});
  // A non-numeric entry.
  check(replaced(threeFrames(), "0 11 1 0 0 21", "0 11 1 zero 0 21"),
        {"line 11", "Seq_Frame0002_StylusToTrackerTransform", "entry 6 \"zero\""});
  // A missing frame: DimSize says 4.
  check(replaced(threeFrames(), "DimSize = 0 0 3", "DimSize = 0 0 4"), {"frame 3 is missing"});
  // A frame beyond DimSize.
  check(replaced(threeFrames(), "DimSize = 0 0 3", "DimSize = 0 0 2"), {"frame 2", "beyond"});
  // No timestamp in a frame.
  check(replaced(threeFrames(), "Seq_Frame0001_Timestamp = 1.6\n", ""), {"Seq_Frame0001_Timestamp"});
  // A non-numeric timestamp.
  check(replaced(threeFrames(), "= 1.6", "= soon"), {"line 10", "Seq_Frame0001_Timestamp"});
  // A status-OK matrix that is not rigid.
  check(replaced(threeFrames(), "1 0 0 10 0 1 0 20", "2 0 0 10 0 1 0 20"), {"line 5", "not a rigid transform"});
  // Header cut before ElementDataFile, no DimSize, a duplicated field.
  check(replaced(threeFrames(), "ElementDataFile = LOCAL\n", ""), {"ElementDataFile"});
  check(replaced(threeFrames(), "DimSize = 0 0 3\n", ""), {"DimSize"});
  check(replaced(threeFrames(), "Seq_Frame0001_Timestamp = 1.6\n",
                 "Seq_Frame0001_Timestamp = 1.6\nSeq_Frame0001_Timestamp = 1.6\n"),
        {"line 11", "twice"});
  EXPECT_NE(errorOf([&] { readPlusSequence(tmp.file("absent.igs.mha")); }).find("cannot open"), std::string::npos);
}

TEST(CalibrationFiles, PoseCsvRoundTripAndErrors) {
  test::TempDir tmp;
  PoseTable t;
  t.poses = {makeRigid(rotationFromEulerXYZ(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3)), makeTranslation(Vec3(-4, 5, 6.25))};
  writePoseCsv(t, tmp.file("p.csv"));
  const PoseTable r = readPoseCsv(tmp.file("p.csv"));
  ASSERT_EQ(r.poses.size(), 2u);
  EXPECT_LT((r.poses[0] - t.poses[0]).norm(), 1e-15);
  EXPECT_TRUE(r.timestamps.empty());
  t.timestamps = {0.5, 0.75};
  writePoseCsv(t, tmp.file("pt.csv"));
  EXPECT_EQ(readPoseCsv(tmp.file("pt.csv")).timestamps, t.timestamps);
  std::ifstream in(tmp.file("pt.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "timestamp,m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33");

  const std::string p = tmp.file("bad.csv");
  const std::string h = "m00,m01,m02,m03,m10,m11,m12,m13,m20,m21,m22,m23,m30,m31,m32,m33\n";
  write(p, "x,y,z\n1,2,3\n");
  EXPECT_NE(errorOf([&] { readPoseCsv(p); }).find("line 1"), std::string::npos);
  write(p, h + "1,0,0,0,0,1,0,0,0,0,1,0,0,0,1\n");
  EXPECT_NE(errorOf([&] { readPoseCsv(p); }).find("line 2: expected 16 numbers, got 15"), std::string::npos);
  write(p, h + "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1\n1,0,0,0,0,1,0,x,0,0,1,0,0,0,0,1\n");
  EXPECT_NE(errorOf([&] { readPoseCsv(p); }).find("line 3: column m13"), std::string::npos);
  write(p, h + "1,0,0,0,0,1,0,0,0,0,3,0,0,0,0,1\n");
  EXPECT_NE(errorOf([&] { readPoseCsv(p); }).find("not a rigid transform"), std::string::npos);
  write(p, h + "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,nan\n");
  EXPECT_NE(errorOf([&] { readPoseCsv(p); }).find("not finite"), std::string::npos);
}

TEST(CalibrationFiles, CalibrationJsonRoundTripAndValidation) {
  test::TempDir tmp;
  TrackerCalibrationRecord c;
  c.trackerToFG = makeRigid(rotationFromEulerXYZ(Vec3(0.3, -0.2, 1.0)), Vec3(10, 20, -30));
  c.date = utcNowIso8601();
  c.inputs = {{"ct", "/data/ct.nrrd"}, {"points", "/data/tips.csv"}};
  c.freMm = 0.31;
  c.treLooMm = 0.42;
  c.scale = 1.0004;
  c.points.push_back({1, Vec3(1, 2, 3), Vec3(4, 5, 6), 0.2, 0.3});
  c.points.push_back({2, Vec3(7, 8, 9), Vec3(1, 1, 1), 0.25, std::nan("")});
  writeTrackerCalibration(c, tmp.file("TrackerToFG.json"));
  const TrackerCalibrationRecord r = readTrackerCalibration(tmp.file("TrackerToFG.json"));
  EXPECT_LT((r.trackerToFG - c.trackerToFG).norm(), 1e-12);
  EXPECT_EQ(r.date, c.date);
  EXPECT_EQ(r.inputs, c.inputs);
  EXPECT_EQ(r.points.size(), 2u);
  EXPECT_TRUE(std::isnan(r.points[1].treLooMm)); // written as null
  EXPECT_EQ(r.points[1].id, 2);
  // ISO 8601 UTC.
  EXPECT_EQ(c.date.size(), 20u);
  EXPECT_EQ(c.date[10], 'T');
  EXPECT_EQ(c.date.back(), 'Z');

  ToolCalibrationRecord t;
  t.tipToTool = makeRigid(Mat3::Identity(), Vec3(0, 0, 150));
  t.name = tipTransformName("StylusToTracker");
  EXPECT_EQ(t.name, "StylusTipToStylus");
  EXPECT_EQ(tipTransformName("NeedleToTracker"), "NeedleTipToNeedle");
  EXPECT_EQ(tipTransformName("ToolToTracker"), "ToolTipToTool");
  writeToolCalibration(t, tmp.file("tip.json"));
  EXPECT_LT((readToolCalibration(tmp.file("tip.json")).tipToTool - t.tipToTool).norm(), 1e-12);

  // Validation names the file and the field.
  write(tmp.file("x.json"), R"({"format": "mtfn-calibration/1", "TrackerToFG": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]})");
  std::string e = errorOf([&] { readTrackerCalibration(tmp.file("x.json")); });
  EXPECT_NE(e.find(tmp.file("x.json")), std::string::npos);
  EXPECT_NE(e.find("TrackerToFG"), std::string::npos) << e;
  write(tmp.file("y.json"), R"({"format": "mtfn-result/1"})");
  EXPECT_NE(errorOf([&] { readTrackerCalibration(tmp.file("y.json")); }).find("format"), std::string::npos);
  EXPECT_NE(errorOf([&] { readToolCalibration(tmp.file("y.json")); }).find("mtfn-tool-calibration/1"),
            std::string::npos);
}

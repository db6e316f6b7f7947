// mtfn drr: the command writes the same DRR the engine computes, and maps bad input to the
// documented exit codes (Docs/Formats.md).
#include "DRR/RayCaster.h"
#include "DRR/SiddonTracer.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/VolumeIO.h"
#include "TestDRRSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

using namespace mtfn;
using namespace mtfn::drrtest;

namespace {

void writePose(const Mat4& T, const std::string& path) {
  nlohmann::json j;
  j["format"] = "mtfn-pose/1";
  for (int r = 0; r < 4; ++r) j["PatientToSource"].push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  std::ofstream(path) << j.dump(2);
}

struct Case {
  test::TempDir dir;
  VolumeF ct;
  CArmSpec carm;
  Mat4 pose;
};

void makeCase(Case& c) {
  c.ct = torsoLikeMu({60, 50, 48}, Vec3(2.0, 2.0, 2.5));
  for (float& x : c.ct.voxels) x = std::round((x / static_cast<float>(kMuWater70keV) - 1.0f) * 1000.0f);
  writeVolume(c.ct, c.dir.file("ct.nrrd"), VoxelType::Int16);
  c.carm.width = 80;
  c.carm.height = 64;
  c.carm.pixelSpacing = Vec2(1.5, 1.6);
  c.carm.sid = 1000;
  c.carm.principalPoint = Vec2(41.2, 30.7);
  writeCArm(c.carm, c.dir.file("carm.json"));
  c.pose = lookAt(Vec3(90, -600, 40), Vec3(0, 0, 0), Vec3(0, 0, 1));
  writePose(c.pose, c.dir.file("pose.json"));
}

bool haveCli() { return std::filesystem::exists(MTFN_CLI); }

} // namespace

TEST(DRRCommand, WritesTheEngineDrr) {
  if (!haveCli()) GTEST_SKIP() << "the mtfn tool is not built (" << MTFN_CLI << ")";
  Case c;
  makeCase(c);
  const AttenuationVolume vol = AttenuationVolume::fromCT(c.ct);
  const std::string args = "drr --ct '" + c.dir.file("ct.nrrd") + "' --carm '" + c.dir.file("carm.json") +
                           "' --pose '" + c.dir.file("pose.json") + "' --threads 2 -o ";

  auto r = test::runCli(args + "'" + c.dir.file("l1.mha") + "'");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const cv::Mat l1 = readImage(c.dir.file("l1.mha"));
  const cv::Mat ref = castDrr(vol, c.carm.camera(), c.pose);
  ASSERT_EQ(l1.size(), ref.size());
  EXPECT_GT(maxValue(ref), 1.0);
  EXPECT_EQ(maxAbsDiff(l1, ref), 0.0);

  r = test::runCli(args + "'" + c.dir.file("l4.mha") + "' --level 4 --step 0.7 --sampling voxel-planes");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  RayCastOptions o;
  o.sampling = RaySampling::VoxelPlanes;
  const cv::Mat l4 = readImage(c.dir.file("l4.mha"));
  EXPECT_EQ(l4.cols, 20);
  EXPECT_EQ(l4.rows, 16);
  EXPECT_EQ(maxAbsDiff(l4, castDrr(vol, c.carm.camera().atLevel(4), c.pose, o)), 0.0);

  r = test::runCli(args + "'" + c.dir.file("ex.mha") + "' --exact --level 2");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_LT(maxAbsDiff(readImage(c.dir.file("ex.mha")), siddonDrr(vol, c.carm.camera().atLevel(2), c.pose)), 1e-6);
}

TEST(DRRCommand, BadInputExitCodes) {
  if (!haveCli()) GTEST_SKIP() << "the mtfn tool is not built (" << MTFN_CLI << ")";
  Case c;
  makeCase(c);
  const std::string base = "drr --ct '" + c.dir.file("ct.nrrd") + "' --carm '" + c.dir.file("carm.json") + "' ";
  const std::string out = " -o '" + c.dir.file("o.mha") + "'";
  // Usage: a required option missing, a missing file, a bad value.
  EXPECT_EQ(test::runCli(base + out).exitCode, 1);
  EXPECT_EQ(test::runCli(base + "--pose '" + c.dir.file("nope.json") + "'" + out).exitCode, 1);
  EXPECT_EQ(test::runCli(base + "--pose '" + c.dir.file("pose.json") + "' --step -1" + out).exitCode, 1);
  // Invalid input: a scaled pose, the source inside the CT, a level larger than the image.
  Mat4 scaled = c.pose;
  scaled.topLeftCorner<3, 3>() *= 2.0;
  writePose(scaled, c.dir.file("scaled.json"));
  auto r = test::runCli(base + "--pose '" + c.dir.file("scaled.json") + "'" + out);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  writePose(lookAt(Vec3(1, 2, 3), Vec3(0, 500, 0), Vec3(0, 0, 1)), c.dir.file("inside.json"));
  r = test::runCli(base + "--pose '" + c.dir.file("inside.json") + "'" + out);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("inside the volume"), std::string::npos) << r.err;
  EXPECT_EQ(test::runCli(base + "--pose '" + c.dir.file("pose.json") + "' --level 100" + out).exitCode, 2);
  EXPECT_FALSE(std::filesystem::exists(c.dir.file("o.mha")));
}

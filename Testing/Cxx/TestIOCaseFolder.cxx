// The case-folder writer against the reader (IO/CaseFolder.h): what writeCase puts in a
// folder, readCase gives back (the line integral bit-exact, the counts through -ln(I/I0)).
#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/ImageIO.h"
#include "IO/VolumeIO.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

using namespace mtfn;
namespace fs = std::filesystem;

namespace {

CaseFolderContent someCase(const std::string& ctPath) {
  CaseFolderContent c;
  c.ctPath = ctPath;
  c.carm.width = 12;
  c.carm.height = 8;
  c.carm.pixelSpacing = Vec2(0.5, 0.5);
  c.carm.sid = 1000;
  c.fluoro = cv::Mat(8, 12, CV_32F);
  for (int v = 0; v < 8; ++v)
    for (int u = 0; u < 12; ++u) c.fluoro.at<float>(v, u) = 0.1f * float(u) + 0.37f * float(v) + 1e-3f;
  c.frame.name = "two spheres";
  c.frame.fiducials = {{1, Fiducial::Layer::Top, Vec3(1, 2, 3), 4}, {2, Fiducial::Layer::Bottom, Vec3(-5, 6, -7), 4}};
  c.initPatientToFG = makeRigid(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix(), Vec3(1, -2, 3));
  c.truth = CaseTruth{makeRigid(Mat3::Identity(), Vec3(0, 0, 700)), makeRigid(Mat3::Identity(), Vec3(5, 0, 600))};
  c.targets = {Vec3(1.5, -2.25, 3), Vec3(4, 5, 6)};
  RegistrationResult r;
  r.method = RegistrationMethod::Ours;
  r.PatientToSource = c.truth->PatientToSource;
  c.results = {{"ours", r}};
  return c;
}

std::string someCT(const test::TempDir& tmp) {
  const std::string path = tmp.file("volume.nrrd");
  writeVolume(VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(0, 0, 0), Mat3::Identity(), 0.0f), path);
  return path;
}

} // namespace

TEST(IOCaseFolder, LineIntegralCaseReadsBackExactly) {
  test::TempDir tmp;
  const CaseFolderContent c = someCase(someCT(tmp));
  const std::string folder = tmp.file("case");
  fs::create_directories(folder);
  writeImage(cv::Mat(8, 12, CV_32F, cv::Scalar(1)), folder + "/fluoro.png", ImageDepth::UInt16); // a stale one
  writeCase(folder, c);
  EXPECT_FALSE(fs::exists(folder + "/fluoro.png")) << "the folder must hold one fluoro";
  EXPECT_FALSE(fs::exists(folder + "/preview.png")) << "no preview asked for";
  EXPECT_TRUE(fs::exists(folder + "/result_ours.json"));
  EXPECT_TRUE(fs::is_symlink(folder + "/ct.nrrd"));
  EXPECT_EQ(fs::read_symlink(folder + "/ct.nrrd"), fs::path("../volume.nrrd")) << "relative, so the tree can move";

  const EvaluationCase back = readCase(folder);
  EXPECT_EQ(cv::norm(back.fluoroLineIntegral, c.fluoro, cv::NORM_INF), 0.0);
  EXPECT_EQ(back.carm.width, 12);
  EXPECT_EQ(back.frame.fiducials.size(), 2u);
  EXPECT_TRUE(back.initPatientToFG.isApprox(c.initPatientToFG, 1e-12));
  ASSERT_TRUE(back.truth.has_value());
  EXPECT_TRUE(back.truth->PatientToSource.isApprox(c.truth->PatientToSource, 1e-12));
  ASSERT_EQ(back.targets.size(), 2u);
  EXPECT_EQ(back.targets[0], c.targets[0]);
  EXPECT_EQ(fs::canonical(back.ctPath), fs::canonical(c.ctPath));
}

TEST(IOCaseFolder, DisplayCaseStoresCountsAndAPreview) {
  test::TempDir tmp;
  CaseFolderContent c = someCase(someCT(tmp));
  c.carm.intensity = CArmSpec::Intensity::Display;
  c.carm.polarity = CArmSpec::Polarity::AttenuatingDark;
  c.carm.i0 = 2000;
  const cv::Mat L = c.fluoro.clone();
  cv::Mat counts;
  cv::exp(-L, counts);
  counts = counts * 2000.0;
  c.fluoro = cv::Mat(counts.size(), CV_32F);
  for (int v = 0; v < counts.rows; ++v)
    for (int u = 0; u < counts.cols; ++u) c.fluoro.at<float>(v, u) = std::round(counts.at<float>(v, u));
  c.previewLineIntegral = L;
  const std::string folder = tmp.file("case");
  fs::create_directories(folder);
  writeImage(L, folder + "/fluoro.mha"); // a stale one
  writeCase(folder, c);
  EXPECT_FALSE(fs::exists(folder + "/fluoro.mha"));
  const cv::Mat preview = readImage(folder + "/preview.png");
  EXPECT_EQ(preview.size(), L.size());

  const EvaluationCase back = readCase(folder);
  for (int v = 0; v < L.rows; ++v)
    for (int u = 0; u < L.cols; ++u)
      EXPECT_NEAR(back.fluoroLineIntegral.at<float>(v, u), -std::log(c.fluoro.at<float>(v, u) / 2000.0), 1e-5);
}

TEST(IOCaseFolder, CTWithoutExtensionIsAnInputError) {
  test::TempDir tmp;
  const std::string ct = tmp.file("volume");
  fs::copy_file(someCT(tmp), ct);
  const CaseFolderContent c = someCase(ct);
  EXPECT_THROW(writeCase(tmp.file("case"), c), InputError);
}

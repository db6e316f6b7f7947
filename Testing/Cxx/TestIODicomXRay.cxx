// DICOM X-ray geometry (Logic/IO/XRayDicom.h) on the real files in ../shared/data/xray
// (skipped when absent). Oracle: the tag values as stored in the files (read independently
// with a byte scan when this test was written: IM5 SID 931, SOD 720, ImagerPixelSpacing
// 0.390625, angles -26.5 / -32.70, 16 frames of 512 x 512, JPEG Lossless; IM1 without
// ImagerPixelSpacing; the WG04 angiogram without any geometry tag).
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/XRayDicom.h"

#include <fstream>

namespace {

using namespace mtfn;
using mtfn::test::expectInputError;

TEST(IODicomXRay, MultiFrameJpegLosslessWithGeometry) {
  MTFN_REQUIRE_SHARED(path, "xray/vukicevic_phantom_IM5.dcm");
  const XRayDicomFrame f0 = readXRayDicom(path, 0);
  const XRayDicomFrame f9 = readXRayDicom(path, 9);
  const XRayDicomGeometry& g = f0.geometry;
  EXPECT_EQ(g.width, 512);
  EXPECT_EQ(g.height, 512);
  EXPECT_EQ(g.frames, 16);
  EXPECT_EQ(g.modality, "XA");
  EXPECT_DOUBLE_EQ(*g.sid, 931);
  EXPECT_DOUBLE_EQ(*g.sod, 720);
  ASSERT_TRUE(g.imagerPixelSpacing.has_value());
  EXPECT_DOUBLE_EQ(g.imagerPixelSpacing->x(), 0.390625);
  EXPECT_DOUBLE_EQ(g.imagerPixelSpacing->y(), 0.390625);
  EXPECT_DOUBLE_EQ(*g.primaryDeg, -26.5);
  EXPECT_DOUBLE_EQ(*g.secondaryDeg, -32.7);
  EXPECT_DOUBLE_EQ(*g.intensifierSize, 204.8);
  // Decoded 8-bit pixels: within 0..255, not uniform, and frames differ.
  double lo = 0, hi = 0;
  cv::minMaxLoc(f0.image, &lo, &hi);
  EXPECT_GE(lo, 0);
  EXPECT_LE(hi, 255);
  EXPECT_GT(hi - lo, 50);
  EXPECT_GT(cv::norm(f0.image, f9.image, cv::NORM_L1), 0);
  const CArmSpec c = carmFromDicom(g, {}, path);
  EXPECT_EQ(c.width, 512);
  EXPECT_DOUBLE_EQ(c.sid, 931);
  EXPECT_DOUBLE_EQ(*c.sod, 720);
  EXPECT_DOUBLE_EQ(c.pixelSpacing.x(), 0.390625);
  ASSERT_TRUE(c.angles.has_value());
  EXPECT_DOUBLE_EQ(c.angles->primary, -26.5);
  EXPECT_EQ(c.intensity, CArmSpec::Intensity::Display);
  EXPECT_EQ(c.polarity, CArmSpec::Polarity::AttenuatingDark);
  expectInputError([&] { readXRayDicom(path, 16); }, path, "frame 16 does not exist");
}

TEST(IODicomXRay, MissingImagerPixelSpacingIsAnErrorUnlessGiven) {
  MTFN_REQUIRE_SHARED(path, "xray/vukicevic_phantom_IM1.dcm");
  const XRayDicomFrame f = readXRayDicom(path, 0);
  EXPECT_EQ(f.geometry.frames, 14);
  EXPECT_DOUBLE_EQ(*f.geometry.sid, 860);
  EXPECT_FALSE(f.geometry.imagerPixelSpacing.has_value());
  expectInputError([&] { carmFromDicom(f.geometry, {}, path); }, path, "ImagerPixelSpacing (0018,1164)");
  CArmFromDicomOptions o;
  o.pixelSpacing = 0.4;
  const CArmSpec c = carmFromDicom(f.geometry, o, path);
  EXPECT_DOUBLE_EQ(c.pixelSpacing.x(), 0.4);
  EXPECT_DOUBLE_EQ(c.sid, 860);
}

TEST(IODicomXRay, FileWithoutGeometryTagsNamesThem) {
  MTFN_REQUIRE_SHARED(path, "xray/wg04_XA1_cerebral_angiogram.dcm");
  const XRayDicomFrame f = readXRayDicom(path, 0);
  EXPECT_EQ(f.geometry.width, 1024);
  EXPECT_EQ(f.geometry.frames, 1);
  EXPECT_FALSE(f.geometry.sid.has_value());
  try {
    carmFromDicom(f.geometry, {}, path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("(0018,1110)"), std::string::npos) << m;
    EXPECT_NE(m.find("(0018,1164)"), std::string::npos) << m;
  }
}

TEST(IODicomXRay, NotDicom) {
  mtfn::test::TempDir dir;
  std::ofstream(dir.file("x.dcm")) << "not dicom";
  expectInputError([&] { readXRayDicom(dir.file("x.dcm")); }, "x.dcm", "not a DICOM file");
}

} // namespace

// Independent implementation check: our DRRs against `plastimatch drr` (Debian package
// plastimatch) on the same CT and geometry. This is the test that proves the geometry
// convention (Docs/Conventions.md) end to end: pose, detector axes, principal point, pixel
// spacing, volume origin and spacing.
//
// plastimatch 1.9.4 (Docs/Dependencies.md): mu = 0.022/mm (1 + HU/1000) above -800 HU and 0 at or
// below; output = line integral / 10; the first number of -r, -z and -c is the image
// column; it ignores the volume's direction matrix (so the CT here has identity
// direction) and takes the geometry as isocentre, source-axis distance, detector normal
// (-n, pointing from the detector to the source) and view-up (--vup, toward row 0); -y is
// avoided because it reads degrees as radians. Pixel (r, c) lies at
// detector centre + (c - ic_col) * s_col * right + (r - ic_row) * s_row * down.
#include "DRR/RayCaster.h"
#include "DRR/SiddonTracer.h"
#include "TestDRRSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace mtfn;
using namespace mtfn::drrtest;

namespace {

bool havePlastimatch() { return std::system("command -v plastimatch >/dev/null 2>&1") == 0; }

/// Minimal MetaImage writer (header + raw int16 in one file); the CT of this test holds
/// integral HU, identity direction.
void writeMhaInt16(const VolumeF& v, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  f << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    << "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n";
  f.precision(17);
  f << "Offset = " << v.origin.x() << " " << v.origin.y() << " " << v.origin.z() << "\n"
    << "ElementSpacing = " << v.spacing.x() << " " << v.spacing.y() << " " << v.spacing.z() << "\n"
    << "DimSize = " << v.size[0] << " " << v.size[1] << " " << v.size[2] << "\n"
    << "ElementType = MET_SHORT\nElementDataFile = LOCAL\n";
  std::vector<std::int16_t> data(v.voxels.size());
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::int16_t>(std::lround(v.voxels[i]));
  f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * 2));
  ASSERT_TRUE(f.good());
}

/// [1 2 1]/4 along each axis, three times: edges ramp over a few voxels, so the trilinear field
/// and the exact tracer's piecewise-constant one differ little (a "smooth-ish" CT).
void smooth(VolumeF& v) {
  const auto& n = v.size;
  std::vector<float> tmp(v.voxels.size());
  for (int pass = 0; pass < 3; ++pass)
    for (int axis = 0; axis < 3; ++axis) {
      const std::ptrdiff_t stride = axis == 0 ? 1 : axis == 1 ? n[0] : static_cast<std::ptrdiff_t>(n[0]) * n[1];
      for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
          for (int i = 0; i < n[0]; ++i) {
            const int c = axis == 0 ? i : axis == 1 ? j : k;
            const size_t o = v.offset(i, j, k);
            const float lo = c > 0 ? v.voxels[o - stride] : 0.0f, hi = c + 1 < n[axis] ? v.voxels[o + stride] : 0.0f;
            tmp[o] = 0.25f * lo + 0.5f * v.voxels[o] + 0.25f * hi;
          }
      v.voxels.swap(tmp);
    }
}

/// A smooth torso-like CT in HU whose values avoid (-1000, -800]: there plastimatch's map
/// (0) and ours (mu_w (1 + HU/1000) > 0) differ, everywhere else they agree for mu_w = 0.022.
VolumeF torsoCT() {
  VolumeF mu = torsoLikeMu({130, 108, 116}, Vec3(1.22, 1.15, 1.3));
  smooth(mu);
  mu.origin += Vec3(3.25, -7.5, 11.0); // off-centre origin: plastimatch must honour it
  VolumeF ct = mu;
  for (float& x : ct.voxels) {
    float hu = std::round((x / 0.019f - 1.0f) * 1000.0f); // the torso's mu at mu_w = 0.019
    if (hu <= -800.0f) hu = -1000.0f;
    x = hu;
  }
  return ct;
}

struct PlastimatchResult {
  cv::Mat image; ///< line integral (output x 10), CV_32F, rows = v
  Mat34 P;       ///< its projection matrix, rows: column, row, depth
  Vec2 ic;       ///< its image centre (column, row)
  double seconds = 0;
};

PlastimatchResult runPlastimatch(const std::string& mha, const CArmCamera& cam, const Mat4& patientToSource,
                                 const std::string& algorithm, const test::TempDir& dir) {
  const Mat4 toPatient = invertRigid(patientToSource);
  const Vec3 src = toPatient.topRightCorner<3, 1>();
  const Vec3 yS = toPatient.block<3, 1>(0, 1), zS = toPatient.block<3, 1>(0, 2);
  const double sad = 500.0; // any point of the principal ray serves as isocentre
  const Vec3 iso = src + sad * zS;
  std::ostringstream cmd;
  cmd.precision(12);
  cmd << "plastimatch drr -t raw -i " << algorithm << " -r \"" << cam.width() << " " << cam.height() << "\" -z \""
      << cam.width() * cam.pixelSpacing().x() << " " << cam.height() * cam.pixelSpacing().y() << "\" -c \""
      << cam.principalPoint().x() << " " << cam.principalPoint().y() << "\" --sad " << sad << " --sid " << cam.sid()
      << " -o \"" << iso.x() << " " << iso.y() << " " << iso.z() << "\" -n \"" << -zS.x() << " " << -zS.y() << " "
      << -zS.z() << "\" --vup \"" << -yS.x() << " " << -yS.y() << " " << -yS.z() << "\" -O '" << dir.file("drr")
      << "' '" << mha << "' > '" << dir.file("log.txt") << "' 2>&1";
  PlastimatchResult r;
  if (std::system(cmd.str().c_str()) != 0) {
    ADD_FAILURE() << "plastimatch failed: " << cmd.str();
    return r;
  }
  std::ifstream raw(dir.file("drr0000.raw"), std::ios::binary);
  r.image = cv::Mat(cam.height(), cam.width(), CV_32F);
  raw.read(reinterpret_cast<char*>(r.image.data), static_cast<std::streamsize>(r.image.total() * 4));
  EXPECT_TRUE(raw.good()) << "plastimatch wrote no image of " << cam.width() << "x" << cam.height();
  r.image *= 10.0; // plastimatch reports the line integral / 10
  std::ifstream txt(dir.file("drr0000.txt"));
  txt >> r.ic.x() >> r.ic.y();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) txt >> r.P(i, j);
  EXPECT_TRUE(txt.good()) << "cannot read plastimatch's projection matrix";
  std::ifstream log(dir.file("log.txt"));
  std::string line;
  while (std::getline(log, line))
    if (line.rfind("Total time:", 0) == 0) r.seconds = std::atof(line.c_str() + 11);
  return r;
}

void compareWithPlastimatch(const CArmCamera& cam, const Mat4& pose, const char* what) {
  const test::TempDir dir;
  const VolumeF ct = torsoCT();
  writeMhaInt16(ct, dir.file("ct.mha"));
  AttenuationOptions ao;
  ao.muWater = 0.022;
  const AttenuationVolume vol = AttenuationVolume::fromCT(ct, ao);

  const PlastimatchResult pl = runPlastimatch(dir.file("ct.mha"), cam, pose, "exact", dir);
  ASSERT_FALSE(pl.image.empty());

  // 1. Its geometry is ours: the projection matrix it reports maps patient points to the
  //    same pixels as K [R|t] (its rows give offsets from its image centre).
  EXPECT_NEAR(pl.ic.x(), cam.principalPoint().x(), 1e-5) << what; // stored as float
  EXPECT_NEAR(pl.ic.y(), cam.principalPoint().y(), 1e-5) << what;
  const Vec3 centre = ct.center();
  for (const Vec3& X : {centre, Vec3(centre + Vec3(40, -25, 30)), Vec3(centre + Vec3(-35, 20, -45))}) {
    const Vec3 h = pl.P * X.homogeneous();
    const Vec2 theirs(pl.ic.x() + h.x() / h.z(), pl.ic.y() + h.y() / h.z());
    const Vec2 ours = cam.project(pose, X);
    // It prints the matrix with 9 significant digits: agreement to ~1e-6 px.
    EXPECT_LT((theirs - ours).norm(), 1e-4)
        << what << ": point " << X.transpose() << " theirs " << theirs.transpose() << " ours " << ours.transpose();
  }

  // 2. The exact tracers agree to float rounding (same voxel boxes, same segments).
  const cv::Mat exact = siddonDrr(vol, cam, pose);
  EXPECT_GT(maxValue(exact), 1.0) << what;
  EXPECT_LT(relativeRms(exact, pl.image), 1e-4) << what;
  EXPECT_LT(maxAbsDiff(exact, pl.image), 1e-4 * maxValue(exact)) << what;

  // 3. The fast ray caster, both samplings, within 1 % RMS (relative to our image's RMS).
  //    What remains is the trilinear vs piecewise-constant field, largest for rays that run
  //    along grid axes tangent to organ walls (here 0.1 % oblique, 0.5 % AP, 0.8 % lateral).
  for (RaySampling s : {RaySampling::Uniform, RaySampling::VoxelPlanes}) {
    RayCastOptions o;
    o.sampling = s;
    const cv::Mat ours = castDrr(vol, cam, pose, o);
    cv::Mat d = ours - pl.image;
    EXPECT_LT(rms(d) / rms(ours), 0.01) << what << ", " << raySamplingName(s);
  }
}

} // namespace

TEST(DRRPlastimatch, SimpleAPView) {
  if (!havePlastimatch()) GTEST_SKIP() << "plastimatch is not on PATH (Debian package plastimatch)";
  // Square detector, centred principal point, principal ray along +y (LPS posterior ->
  // anterior), rows toward the feet.
  const CArmCamera cam(64, 64, 1000.0, Vec2(2.0, 2.0));
  compareWithPlastimatch(cam, lookAt(Vec3(0, 550, 0), Vec3(0, 0, 0), Vec3(0, 0, 1)), "AP");
}

TEST(DRRPlastimatch, ObliqueRolledViewNonSquareOffCentre) {
  if (!havePlastimatch()) GTEST_SKIP() << "plastimatch is not on PATH (Debian package plastimatch)";
  // Oblique pose with roll, non-square detector, different pixel spacings along u and v,
  // principal point away from the centre.
  const CArmCamera cam(90, 62, 980.0, Vec2(2.3, 1.9), Vec2(38.3, 35.6));
  compareWithPlastimatch(cam, lookAt(Vec3(330, -420, 150), Vec3(5, -3, 8), Vec3(0.25, 0.1, 1)), "oblique");
}

TEST(DRRPlastimatch, LateralView) {
  if (!havePlastimatch()) GTEST_SKIP() << "plastimatch is not on PATH (Debian package plastimatch)";
  const CArmCamera cam(70, 80, 1100.0, Vec2(2.2, 2.4), Vec2(36.0, 37.2));
  compareWithPlastimatch(cam, lookAt(Vec3(-600, 20, -15), Vec3(2, 4, -6), Vec3(0, -0.1, 1)), "lateral");
}

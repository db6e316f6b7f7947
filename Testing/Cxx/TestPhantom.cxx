// Phantom generator: shapes land where their definitions say (centroids to 0.05 mm),
// partial-volume edges are consistent, HU of each material as documented.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

using namespace mtfn;

namespace {

FrameDefinition bundledFrame() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }
PyramidDefinition bundledPyramid() { return readPyramid(MTFN_SOURCE_DIR "/Resources/Phantoms/Pyramid13.pyramid.json"); }

/// Centroid of (v - background) over the voxels within `radius` mm of `guess`. With a
/// uniform background this is exactly the centroid of the painted coverage fractions.
Vec3 centroid(const VolumeF& v, const Vec3& guess, double radius, float background) {
  const Vec3 c = v.continuousIndex(guess);
  const Vec3 reach = Vec3::Constant(radius).cwiseQuotient(v.spacing) + Vec3::Constant(2);
  double w = 0;
  Vec3 acc = Vec3::Zero();
  for (int k = std::max(0, int(c.z() - reach.z())); k <= std::min(v.size[2] - 1, int(c.z() + reach.z())); ++k)
    for (int j = std::max(0, int(c.y() - reach.y())); j <= std::min(v.size[1] - 1, int(c.y() + reach.y())); ++j)
      for (int i = std::max(0, int(c.x() - reach.x())); i <= std::min(v.size[0] - 1, int(c.x() + reach.x())); ++i) {
        const Vec3 p = v.physicalPoint(Vec3(i, j, k));
        if ((p - guess).norm() > radius) continue;
        const double x = v.at(i, j, k) - background;
        w += x;
        acc += x * p;
      }
  return acc / w;
}

float valueAt(const VolumeF& v, const Vec3& p) {
  const Vec3 c = v.continuousIndex(p);
  return v.at(int(std::lround(c.x())), int(std::lround(c.y())), int(std::lround(c.z())));
}

} // namespace

TEST(Phantom, BundledFrameFollowsTheDesign) {
  const FrameDefinition f = bundledFrame();
  ASSERT_EQ(f.fiducials.size(), 19u);
  int top = 0, bottom = 0;
  for (const auto& d : f.fiducials) {
    (d.layer == Fiducial::Layer::Top ? top : bottom)++;
    EXPECT_DOUBLE_EQ(d.diameter, 4.0);
    // Whole sphere inside the 60 x 60 mm region.
    EXPECT_LE(std::abs(d.center.x()) + 2.0, 30.0);
    EXPECT_LE(std::abs(d.center.y()) + 2.0, 30.0);
    EXPECT_DOUBLE_EQ(d.center.z(), d.layer == Fiducial::Layer::Top ? f.layerGap : 0.0);
  }
  EXPECT_EQ(top, 9);
  EXPECT_EQ(bottom, 10);
}

TEST(Phantom, FrameLayoutHasNoSymmetry) {
  // No rotation by 90/180/270 degrees or mirror of the square maps the pattern onto itself:
  // under each, some fiducial is >= 5 mm from every fiducial of its layer.
  const FrameDefinition f = bundledFrame();
  const std::vector<Mat3> maps = [] {
    std::vector<Mat3> m;
    for (int r = 0; r < 4; ++r)
      for (int mirror = 0; mirror < 2; ++mirror) {
        if (r == 0 && mirror == 0) continue;
        Mat3 R = Eigen::AngleAxisd(r * M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
        if (mirror) R = R * Vec3(-1, 1, 1).asDiagonal();
        m.push_back(R);
      }
    return m;
  }();
  for (const Mat3& M : maps) {
    double worst = 0;
    for (const auto& a : f.fiducials) {
      double nearest = 1e9;
      for (const auto& b : f.fiducials)
        if (a.layer == b.layer) nearest = std::min(nearest, (M * a.center - b.center).norm());
      worst = std::max(worst, nearest);
    }
    EXPECT_GE(worst, 5.0) << "the layout maps onto itself under\n" << M;
  }
}

TEST(Phantom, FiducialCentroidsMatchDefinitionInWrittenCT) {
  FrameDefinition f = bundledFrame();
  f.plates.clear(); // uniform air background: the centroid of (HU + 1000) is the sphere's
  PhantomGrid g;
  g.size = {140, 140, 100};
  g.spacing = Vec3(0.5, 0.5, 0.5);
  VolumeF v = generateFramePhantom(f, g);
  test::TempDir tmp;
  writeVolume(v, tmp.file("frame.nrrd"), VoxelType::Float32);
  const VolumeF w = readVolume(tmp.file("frame.nrrd"));
  for (const auto& d : f.fiducials) {
    const Vec3 c = centroid(w, d.center, d.diameter / 2 + 1.5, -1000.0f);
    EXPECT_LT((c - d.center).norm(), 0.05) << "fiducial " << d.id << " at " << c.transpose();
  }
}

TEST(Phantom, CentroidsHoldOnCoarseRotatedGrid) {
  // 0.8 x 0.9 x 1.0 mm voxels and a rotated grid: the edges are supersampled in physical
  // space, so centroids stay put whatever the grid.
  FrameDefinition f = bundledFrame();
  f.plates.clear();
  PhantomGrid g;
  g.size = {100, 100, 70};
  g.spacing = Vec3(0.8, 0.9, 1.0);
  g.direction = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  g.supersampling = 6;
  const VolumeF v = generateFramePhantom(f, g);
  for (const auto& d : f.fiducials) {
    const Vec3 c = centroid(v, d.center, d.diameter / 2 + 2.0, -1000.0f);
    EXPECT_LT((c - d.center).norm(), 0.05) << "fiducial " << d.id;
  }
}

TEST(Phantom, FramePlatesCarryTheirHU) {
  const FrameDefinition f = bundledFrame();
  PhantomGrid g;
  g.size = {130, 130, 60};
  g.spacing = Vec3(1, 1, 1);
  const VolumeF v = generateFramePhantom(f, g);
  for (const auto& p : f.plates) {
    // A point inside the plate, away from coils and spheres.
    const Vec3 inside = p.center + Vec3(0.45 * p.size.x(), 0.05 * p.size.y(), 0.25 * p.size.z());
    EXPECT_FLOAT_EQ(valueAt(v, inside), float(p.hu)) << p.material;
  }
  EXPECT_FLOAT_EQ(valueAt(v, f.fiducials[0].center), float(f.fiducialHU));
  EXPECT_FLOAT_EQ(v.voxels.front(), -1000.0f);
}

TEST(Phantom, PyramidSphereCentroidsMatchDefinition) {
  PyramidDefinition p = bundledPyramid();
  ASSERT_EQ(p.spheres.size(), 13u);
  p.bodyHU = -1000; // air body: uniform background around the half-embedded spheres
  PhantomGrid g;
  g.size = {230, 230, 120};
  g.spacing = Vec3(0.5, 0.5, 0.5);
  const VolumeF v = generatePyramidPhantom(p, nullptr, g);
  for (const auto& s : p.spheres) {
    const Vec3 c = centroid(v, s.center, s.diameter / 2 + 1.5, -1000.0f);
    EXPECT_LT((c - s.center).norm(), 0.05) << "sphere " << s.id;
  }
}

TEST(Phantom, PyramidOnFrameHasBothMaterials) {
  const FrameDefinition f = bundledFrame();
  const PyramidDefinition p = bundledPyramid();
  PhantomGrid g;
  g.size = {130, 130, 110};
  g.spacing = Vec3(1, 1, 1);
  const VolumeF v = generatePyramidPhantom(p, &f, g);
  EXPECT_FLOAT_EQ(valueAt(v, p.spheres[12].center), float(p.sphereHU));
  EXPECT_FLOAT_EQ(valueAt(v, p.steps[0].center + Vec3(30, 0, 0)), float(p.bodyHU));
  EXPECT_FLOAT_EQ(valueAt(v, f.fiducials[3].center), float(f.fiducialHU));
}

TEST(Phantom, TorsoAnatomyAtDocumentedPlaces) {
  PhantomGrid g;
  g.size = {146, 112, 160};
  g.spacing = Vec3(2, 2, 2.5); // the paper's field of view (292 x 224 mm) at coarse voxels
  TorsoPhantomInfo info;
  const VolumeF v = generateTorsoPhantom(g, &info);
  ASSERT_FALSE(info.boneTargets.empty());
  ASSERT_GE(info.stentCrossings.size(), 20u);
  // Vertebral body centre: cancellous bone; a voxel far outside the body: air.
  EXPECT_NEAR(valueAt(v, info.boneTargets[0]), 220.0f, 1.0f);
  EXPECT_FLOAT_EQ(v.at(0, 0, 0), -1000.0f);
  // Aortic lumen (contrast) anterior-left of the spine, at a z away from the stent.
  EXPECT_NEAR(valueAt(v, Vec3(15, 14, 180)), 330.0f, 1.0f);
  // The crossings lie on the lumen wall (radius 10.2 mm about the aorta axis).
  for (const Vec3& c : info.stentCrossings) EXPECT_NEAR(std::hypot(c.x() - 15, c.y() - 14), 10.2, 1e-9);
}

TEST(Phantom, StentWiresCrossAtTheListedTargets) {
  // The paper's in-plane voxels (0.8 mm), 0.5 mm slices, a 100 mm slab around the stent.
  PhantomGrid g;
  g.size = {365, 280, 200};
  g.spacing = Vec3(0.8, 0.8, 0.5);
  TorsoPhantomInfo info;
  const VolumeF v = generateTorsoPhantom(g, &info);
  ASSERT_GE(info.stentCrossings.size(), 20u);
  for (const Vec3& c : info.stentCrossings) {
    // Two 0.5 mm wires fill most of the voxel at their crossing (contrast lumen: 330 HU,
    // wire: 3000 HU), also in the nearest voxel; 2.5 mm along the axis they have parted.
    EXPECT_GT(valueAt(v, c), 900.0f) << c.transpose();
    EXPECT_LT(valueAt(v, c + Vec3(0, 0, 2.5)), valueAt(v, c)) << c.transpose();
  }
}

TEST(Phantom, TorsoScalesIntoSmallGrids) {
  PhantomGrid g;
  g.size = {48, 40, 64};
  g.spacing = Vec3(1, 1, 1);
  const VolumeF v = generateTorsoPhantom(g);
  // The body fits: the grid corners stay air, the centre is tissue.
  EXPECT_FLOAT_EQ(v.at(0, 0, 32), -1000.0f);
  EXPECT_FLOAT_EQ(v.at(47, 39, 32), -1000.0f);
  EXPECT_GT(v.at(24, 20, 32), -200.0f);
}

TEST(Phantom, RejectsBadGrids) {
  PhantomGrid g;
  g.size = {0, 10, 10};
  EXPECT_THROW(generateTorsoPhantom(g), InputError);
  g.size = {10, 10, 10};
  g.spacing = Vec3(1, 0, 1);
  EXPECT_THROW(generateTorsoPhantom(g), InputError);
  g.spacing = Vec3(1, 1, 1);
  g.direction = Vec3(-1, 1, 1).asDiagonal();
  EXPECT_THROW(generateFramePhantom(bundledFrame(), g), InputError);
  FrameDefinition empty;
  g.direction = Mat3::Identity();
  EXPECT_THROW(generateFramePhantom(empty, g), InputError);
}

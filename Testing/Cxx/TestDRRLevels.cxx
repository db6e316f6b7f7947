// Per-level attenuation volumes: the factor rule, sharing between levels, and that a
// level's DRR from its coarse volume stays close to the block average of the
// full-resolution DRR (the fixed image is made that way, Docs/Conventions.md "Levels").
#include "Core/Error.h"
#include "DRR/LevelVolumes.h"
#include "DRR/RayCaster.h"
#include "TestDRRSupport.h"

#include <gtest/gtest.h>

using namespace mtfn;
using namespace mtfn::drrtest;

TEST(DRRLevels, FootprintAndFactorsOfThePaperGeometry) {
  // 1017 px of 0.29 mm, SID 1000, SOD 600: footprint 0.174 mm x k at the isocentre.
  const CArmCamera full(1017, 1017, 1000.0, Vec2(0.29, 0.29));
  EXPECT_NEAR(pixelFootprintMm(full, 600.0), 0.174, 1e-12);
  EXPECT_NEAR(pixelFootprintMm(full.atLevel(8), 600.0), 8 * 0.174, 1e-12);
  const Vec3 sp(0.8, 0.8, 0.5);
  auto f = [&](int k) { return downsampleForFootprint(sp, pixelFootprintMm(full.atLevel(k), 600.0)); };
  EXPECT_EQ(f(1), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(f(2), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(f(4), (std::array<int, 3>{1, 1, 1})); // 0.696 mm: 0.87 and 1.39 voxels round to 1
  EXPECT_EQ(f(8), (std::array<int, 3>{2, 2, 3})); // 1.392 mm: 1.74 and 2.78 voxels
  EXPECT_EQ(downsampleForFootprint(sp, 1.392, 0.5), (std::array<int, 3>{1, 1, 1}));
  // The finer of the two pixel spacings decides.
  EXPECT_NEAR(pixelFootprintMm(CArmCamera(100, 100, 1000.0, Vec2(0.3, 0.2)), 500.0), 0.1, 1e-12);
  EXPECT_THROW(pixelFootprintMm(full, 0.0), InputError);
  EXPECT_THROW(pixelFootprintMm(full, 1200.0), InputError);
  EXPECT_THROW(downsampleForFootprint(sp, -1.0), InputError);
  EXPECT_THROW(downsampleForFootprint(Vec3(0.8, 0, 0.5), 1.0), InputError);
}

TEST(DRRLevels, LevelsShareVolumesAndStayCloseToTheBlockAverage) {
  // A torso at 1 mm: footprints 0.6 k mm (SOD 600 of SID 1000, 1 mm pixels).
  const VolumeF mu = torsoLikeMu({150, 120, 130}, Vec3(1.0, 1.0, 1.0));
  VolumeF ct = mu;
  for (float& x : ct.voxels) x = (x / static_cast<float>(kMuWater70keV) - 1.0f) * 1000.0f;
  const CArmCamera full(256, 224, 1000.0, Vec2(1.0, 1.0), Vec2(130.2, 108.9));
  const Mat4 pose = lookAt(Vec3(60, -600, 40), Vec3(0, 0, 0), Vec3(0, 0.05, 1));
  const LevelVolumes lv(ct, full, 600.0, {1, 2, 4, 8});
  EXPECT_EQ(lv.volume(1).downsampleFactor(), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(&lv.volume(1), &lv.volume(2)); // footprint 1.2 mm rounds to 1 voxel
  EXPECT_EQ(lv.volume(4).downsampleFactor(), (std::array<int, 3>{2, 2, 2}));
  EXPECT_EQ(lv.volume(8).downsampleFactor(), (std::array<int, 3>{5, 5, 5}));
  EXPECT_EQ(lv.memoryBytes(), lv.volume(1).memoryBytes() + lv.volume(4).memoryBytes() + lv.volume(8).memoryBytes());
  EXPECT_THROW(lv.volume(3), InputError);
  EXPECT_THROW(LevelVolumes(ct, full, 600.0, {}), InputError);
  EXPECT_THROW(LevelVolumes(ct, full, 600.0, {0}), InputError);

  // Against the block average of the full-resolution DRR, the coarse volume does about as
  // well as tracing the full-resolution CT at the level (which aliases the edges).
  const cv::Mat ref = castDrr(lv.volume(1), full, pose);
  for (int k : {2, 4, 8}) {
    const cv::Mat avg = blockAverage(ref, k);
    const cv::Mat coarse = castDrr(lv.volume(k), lv.camera(k), pose, lv.castOptions(k));
    const cv::Mat point = castDrr(lv.volume(1), lv.camera(k), pose);
    EXPECT_LT(relativeRms(coarse, avg), std::max(0.02, 1.15 * relativeRms(point, avg))) << "level " << k;
    EXPECT_LT(relativeRms(coarse, avg), 0.05) << "level " << k;
  }
}

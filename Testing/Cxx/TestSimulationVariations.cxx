// The varied simulator (Simulation/ImagingVariations.h, CoilPattern.h): with every variation
// off it is the default simulator bit for bit; each variation against a closed form.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/ImagingVariations.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace mtfn;

namespace {

FrameDefinition frame() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }
VolumeF air() { return VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(0, 0, 0), Mat3::Identity(), -1000.0f); }
/// A 200 mm water cube (0 HU) about the origin.
VolumeF water() { return VolumeF({20, 20, 20}, Vec3(10, 10, 10), Vec3(-95, -95, -95), Mat3::Identity(), 0.0f); }
CArmCamera smallCamera() { return CArmCamera(256, 256, 1000.0, Vec2(1.16, 1.16)); }

/// The frame straight above the source: FG z along the beam, 430 mm away.
Mat4 frontal() { return makeRigid(Mat3::Identity(), Vec3(0, 0, 430)); }

} // namespace

TEST(SimulationVariations, AllOffIsTheDefaultSimulatorBitForBit) {
  const CArmCamera cam = smallCamera();
  const CasePoses p = makeCasePoses(CaseScenario{}, Vec3::Zero());
  SimulationOptions o;
  o.seed = 5;
  const SimulatedFluoro a = simulateFluoro(water(), frame(), cam, p.patientToSource, p.FGToSource, o);
  double used = 0;
  const SimulatedFluoro b = simulateVariedFluoro(water(), frame(), cam, p.patientToSource, p.FGToSource, o, {}, &used);
  EXPECT_EQ(cv::norm(a.lineIntegral, b.lineIntegral, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.counts, b.counts, cv::NORM_INF), 0.0);
  EXPECT_EQ(used, o.photons);
}

TEST(SimulationVariations, CoilTracesHaveTheirLineIntegral) {
  // Distances to each family's centre lines, closed form.
  CoilPattern loops;
  loops.innerHalfSize = 20;
  loops.pitch = 10;
  EXPECT_NEAR(distanceToTrace(loops, Vec2(20, 3)), 0, 1e-12);
  EXPECT_NEAR(distanceToTrace(loops, Vec2(33, 0)), 3, 1e-12); // between the 30 and 40 loops
  CoilPattern grid = loops;
  grid.family = CoilPattern::Family::Grid;
  EXPECT_NEAR(distanceToTrace(grid, Vec2(5, 1)), 0, 1e-12); // lines at +-5, +-15, ...
  EXPECT_NEAR(distanceToTrace(grid, Vec2(1, 2)), 3, 1e-12);
  CoilPattern spiral = loops;
  spiral.family = CoilPattern::Family::Spiral;
  EXPECT_NEAR(distanceToTrace(spiral, Vec2(20 + 10 * 0.25, 0).norm() * Vec2(0, 1)), 0, 1e-9); // theta = 90 deg
  // The image: a pixel whose ray crosses a trace's centre line sees lineIntegral / cos.
  const CArmCamera cam = smallCamera();
  CoilPattern p;
  p.lineIntegral = 0.05;
  p.traceWidthMm = 1.2;
  p.planeZ = -10;
  const cv::Mat L = coilLineIntegral(p, cam, frontal());
  double peak;
  cv::minMaxLoc(L, nullptr, &peak);
  // Rays are oblique by at most atan(half the loops' extent / depth): cos > 0.99.
  EXPECT_GT(peak, 0.05 * 0.9); // pixel centres miss the line centre by up to half a pixel
  EXPECT_LT(peak, 0.05 / 0.99 + 1e-6);
  EXPECT_THROW(coilLineIntegral({CoilPattern::Family::Grid, 0.0}, cam, frontal()), InputError);
}

TEST(SimulationVariations, SphereMaterialScalesTheBlob) {
  const CArmCamera cam = smallCamera();
  SimulationOptions o;
  o.noise = false;
  o.muAir = 0;
  o.frame.plates = false;
  o.frame.coils = false;
  o.focalSpot = 0;
  const Mat4 patient = makeTranslation(Vec3(0, 0, 600));
  double peaks[3];
  for (int m = 0; m < 3; ++m) {
    ImagingVariations v;
    v.sphereMaterial = static_cast<ImagingVariations::SphereMaterial>(m);
    cv::minMaxLoc(simulateVariedFluoro(air(), frame(), cam, patient, frontal(), o, v).noiseFree, nullptr, &peaks[m]);
    // The peak is the chord through the centre (4 mm) times mu, averaged over a pixel's sub-rays.
    EXPECT_NEAR(peaks[m], 4 * sphereMu(v.sphereMaterial), 0.06 * 4 * sphereMu(v.sphereMaterial)) << m;
  }
  EXPECT_NEAR(peaks[1] / peaks[0], 0.6 / 0.062, 0.01 * 0.6 / 0.062);
}

TEST(SimulationVariations, DoseControlScatterAndMtf) {
  const CArmCamera cam = smallCamera();
  const Mat4 patient = makeTranslation(Vec3(0, 0, 600));
  SimulationOptions o;
  o.noise = false;
  o.includeFrame = false;
  o.focalSpot = 0;
  // Dose control behind 200 mm of water: median L = 200 mu_w, photons raised by exp(L - ref).
  ImagingVariations adc;
  adc.automaticDose = true;
  adc.doseReferenceLineIntegral = 2.0;
  double used = 0;
  const SimulatedFluoro w = simulateVariedFluoro(water(), frame(), cam, patient, frontal(), o, adc, &used);
  const double Lw = 200 * o.muWater; // plus air outside the cube (mu_air over ~400 mm)
  EXPECT_NEAR(std::log(used / o.photons), Lw - 2.0, 0.02);
  adc.maxDoseGain = 2;
  simulateVariedFluoro(water(), frame(), cam, patient, frontal(), o, adc, &used);
  EXPECT_DOUBLE_EQ(used, 2 * o.photons);
  // A uniform scatter veil of 25 %: every count is 1.25 times the primary.
  o.muAir = 0;
  ImagingVariations sc;
  sc.scatterFraction = 0.25;
  const SimulatedFluoro s = simulateVariedFluoro(air(), frame(), cam, patient, frontal(), o, sc);
  EXPECT_NEAR(cv::mean(s.counts)[0], 1.25 * o.photons, 1e-3 * o.photons);
  // The MTF blurs a sphere's blob (its peak falls) and keeps its integral.
  o.includeFrame = true;
  o.frame.plates = false;
  o.frame.coils = false;
  const SimulatedFluoro sharp = simulateVariedFluoro(air(), frame(), cam, patient, frontal(), o, {});
  ImagingVariations mtf;
  mtf.mtfSigmaPx = 1.0;
  const SimulatedFluoro soft = simulateVariedFluoro(air(), frame(), cam, patient, frontal(), o, mtf);
  double minSharp, minSoft;
  cv::minMaxLoc(sharp.counts, &minSharp);
  cv::minMaxLoc(soft.counts, &minSoft);
  EXPECT_GT(minSoft, minSharp); // the darkest pixel (a sphere's centre) brightens
  EXPECT_NEAR(cv::sum(soft.counts)[0], cv::sum(sharp.counts)[0], 1e-4 * cv::sum(sharp.counts)[0]);
}

TEST(SimulationVariations, RandomDrawsStayInTheRanges) {
  std::mt19937_64 rng(9);
  int families[3] = {0, 0, 0}, materials[3] = {0, 0, 0};
  for (int k = 0; k < 300; ++k) {
    const ImagingVariations v = randomImagingVariations(rng);
    ASSERT_TRUE(v.coils);
    const CoilPattern& c = *v.coils;
    EXPECT_GE(c.traceWidthMm, 0.3);
    EXPECT_LE(c.traceWidthMm, 1.5);
    EXPECT_GE(c.lineIntegral, 0.01);
    EXPECT_LE(c.lineIntegral, 0.1);
    EXPECT_GE(c.planeZ, -15);
    EXPECT_LE(c.planeZ, 0);
    EXPECT_GE(v.scatterFraction, 0.1);
    EXPECT_LE(v.scatterFraction, 0.4);
    ++families[int(c.family)];
    ++materials[int(v.sphereMaterial)];
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(families[k], 60);
    EXPECT_GT(materials[k], 60);
  }
}

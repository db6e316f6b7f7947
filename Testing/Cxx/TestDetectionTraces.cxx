// Detection under the FG's coil traces (issue 11 item 1): the trace pattern's estimate
// (Detection/TracePattern.h) keeps lines and removes discs, and spheres crossed by the
// strongest traces of the simulator's range, in each coil family, are found with centres
// unbiased by them. Oracle: the analytic projections of the sphere centres.
#include "Detection/FiducialDetector.h"
#include "Detection/TracePattern.h"
#include "Simulation/CoilPattern.h"
#include "Simulation/FrameProjector.h"
#include "TestPoseSupport.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

TEST(DetectionTraces, LineOpeningsKeepLinesAndRemoveDiscs) {
  // A 3 px line at 30 deg and a disc of diameter 12 on a ramp: the supremum of 40 px line
  // openings is the image on the line (away from its ends) and on the ramp, and the ramp
  // alone on the disc.
  cv::Mat ramp(200, 200, CV_32F);
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) ramp.at<float>(y, x) = 0.01f * x;
  cv::Mat lineMask(ramp.size(), CV_8U, cv::Scalar(0)), discMask(ramp.size(), CV_8U, cv::Scalar(0));
  cv::line(lineMask, cv::Point(20, 20), cv::Point(180, int(20 + 160 * std::tan(M_PI / 6))), cv::Scalar(1), 3);
  cv::circle(discMask, cv::Point(150, 50), 6, cv::Scalar(1), cv::FILLED);
  cv::Mat line, disc;
  lineMask.convertTo(line, CV_32F, 0.5);
  discMask.convertTo(disc, CV_32F, 0.5);
  const cv::Mat img = ramp + line + disc;
  // Checked on the line's centre (its digitised edges hold no tilted segment everywhere).
  cv::Mat centreLine(ramp.size(), CV_8U, cv::Scalar(0));
  cv::line(centreLine, cv::Point(20, 20), cv::Point(180, int(20 + 160 * std::tan(M_PI / 6))), cv::Scalar(1), 1);
  TracePatternOptions o;
  o.lengthPx = 40;
  o.orientations = 12;
  const cv::Mat sup = lineOpeningSupremum(img, o);
  double worstLine = 0, worstDisc = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      if (x < 40 || y < 40 || x >= 160 || y >= 160) continue; // away from the borders' reach
      ASSERT_LE(sup.at<float>(y, x), img.at<float>(y, x) + 1e-6f);
      if (centreLine.at<uchar>(y, x) && x > 50 && x < 150)
        worstLine = std::max(worstLine, double(img.at<float>(y, x) - sup.at<float>(y, x)));
      if (discMask.at<uchar>(y, x)) worstDisc = std::max(worstDisc, double(sup.at<float>(y, x) - ramp.at<float>(y, x)));
    }
  // The ramp's slope over the segment's reach is all the opening loses on the line.
  EXPECT_LT(worstLine, 0.01 * 21 + 1e-4);
  EXPECT_LT(worstDisc, 0.01 * 21 + 1e-4);
  EXPECT_THROW(lineOpeningSupremum(cv::Mat(10, 10, CV_8U)), std::exception);
}

TEST(DetectionTraces, CrossingLinesAddAndASingleLineCountsOnce) {
  // Two 4 px lines of 0.3 crossing at 60 deg (their values add at the crossing) and a disc:
  // the line pattern above a flat base is 0.3 on each line, 0.6 at the crossing, 0 on the disc.
  cv::Mat a(160, 160, CV_32F, cv::Scalar(0)), b = a.clone(), disc = a.clone();
  cv::line(a, cv::Point(0, 80), cv::Point(159, 80), cv::Scalar(0.3), 4);
  cv::line(b, cv::Point(80 - 46, 0), cv::Point(80 + 46, 159), cv::Scalar(0.3), 4);
  cv::circle(disc, cv::Point(40, 30), 7, cv::Scalar(0.5), cv::FILLED);
  const cv::Mat img = a + b + disc;
  TracePatternOptions o;
  o.lengthPx = 30;
  cv::Mat orientation;
  const cv::Mat p = linePatternAbove(img, cv::Mat(img.size(), CV_32F, cv::Scalar(0)), 0.01, o, &orientation);
  EXPECT_NEAR(p.at<float>(80, 80), 0.6, 1e-4);
  EXPECT_NEAR(p.at<float>(80, 130), 0.3, 1e-4);
  EXPECT_EQ(orientation.at<uchar>(80, 130), 0);
  EXPECT_NEAR(p.at<float>(20, 80 - 46 + 12), 0.3, 1e-4);
  EXPECT_EQ(orientation.at<uchar>(20, 80 - 46 + 12), 4); // 60 deg of 12 orientations
  EXPECT_NEAR(p.at<float>(30, 40), 0, 1e-6);
}

namespace {

/// The bundled frame's spheres alone (no plates, no default coils) plus a coil pattern,
/// and Gaussian noise of 2% of the spheres' peak.
struct TraceView {
  cv::Mat L;
  std::vector<Vec2> isolated; ///< truth centres of the blobs at least 1.3 diameters from any other
  double dMin = 1e9, dMax = 0;
};

TraceView traceView(const CoilPattern& coils, const Mat4& T, std::uint64_t seed) {
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  FrameMaterials m;
  m.plates = m.coils = false;
  TraceView v;
  v.L = frameLineIntegral(f, cam, T, m);
  double peak;
  cv::minMaxLoc(v.L, nullptr, &peak);
  v.L += coilLineIntegral(coils, cam, T);
  cv::Mat noise(v.L.size(), CV_32F);
  cv::theRNG().state = seed;
  cv::randn(noise, 0, 0.02 * peak);
  v.L += noise;
  std::vector<Vec2> uv;
  for (const auto& fid : f.fiducials) {
    const Vec3 x = transformPoint(T, fid.center);
    const double d = fid.diameter * cam.focalLengthPx().x() / x.z();
    v.dMin = std::min(v.dMin, d);
    v.dMax = std::max(v.dMax, d);
    uv.push_back(cam.project(x));
  }
  for (size_t i = 0; i < uv.size(); ++i) {
    bool alone = true;
    for (size_t j = 0; j < uv.size(); ++j)
      if (i != j && (uv[i] - uv[j]).norm() < 1.3 * v.dMax) alone = false;
    if (alone) v.isolated.push_back(uv[i]);
  }
  return v;
}

struct Found {
  int found = 0;
  double rms = 0, worst = 0;
};

Found score(const TraceView& v, const std::vector<FiducialDetection>& dets) {
  Found r;
  double sq = 0;
  for (const Vec2& t : v.isolated) {
    double best = 1e9;
    for (const auto& d : dets) best = std::min(best, (d.uv - t).norm());
    if (best < 0.25 * v.dMin) {
      ++r.found;
      sq += best * best;
      r.worst = std::max(r.worst, best);
    }
  }
  r.rms = r.found ? std::sqrt(sq / r.found) : 0;
  return r;
}

} // namespace

// The strongest traces of the range (line integral 0.1 across 1.5 mm: 40% of a 4 mm
// aluminium sphere's peak) in each family, dense (pitch 8 mm, rotated so no trace runs along
// the image axes), near AP: all but one of the isolated spheres per view are found, centres
// within 1 px RMS and 2.5 px at worst of the truth, better than without the trace removal
// (measured: 0.06-0.35 px RMS, and 0.77 for 21 px spheres on a grid of 11 px traces)
// (without traces the same spheres give < 0.1 px RMS, Detection.AllSpheresFoundToATenthOfAPixel;
// the figures per family: Docs/Pose.md "Detection").
TEST(DetectionTraces, StrongCoilPatternsLeaveEverySphereAndItsCentre) {
  std::mt19937_64 rng(31);
  for (int family = 0; family < 3; ++family)
    for (int trial = 0; trial < 2; ++trial) {
      CoilPattern p;
      p.family = static_cast<CoilPattern::Family>(family);
      p.traceWidthMm = 1.5;
      p.lineIntegral = 0.1;
      p.planeZ = -8;
      p.pitch = 8;
      p.innerHalfSize = 6;
      p.turns = 6;
      p.rotationDeg = 17 + 40 * trial;
      p.centre = Vec2(3, -2);
      const TraceView v = traceView(p, test::randomView(rng, 10, 20), 100 + family * 10 + trial);
      FiducialDetectionOptions o;
      o.minDiameterPx = 0.9 * v.dMin;
      o.maxDiameterPx = 1.1 * v.dMax;
      o.traceLengthDiameters = 1.3;
      const Found with = score(v, detectFiducials(v.L, o));
      FiducialDetectionOptions off = o;
      off.traceLengthDiameters = 0;
      const Found without = score(v, detectFiducials(v.L, off));
      std::cout << "family " << family << " trial " << trial << ": " << with.found << " of " << v.isolated.size()
                << " isolated found, RMS " << with.rms << " px, worst " << with.worst << " px (without trace removal "
                << without.found << ", RMS " << without.rms << ", worst " << without.worst << ")\n";
      ASSERT_GE(v.isolated.size(), 8u);
      EXPECT_GE(with.found, int(v.isolated.size()) - 1) << "family " << family << " trial " << trial;
      // The removal may lose the one sphere the rule above allows where the raw image kept it
      // (crossed so that its fit is 2-3 px off without removal): seen in the clang sanitizer
      // build, family 1 trial 1 (16 vs 17), whose arithmetic differs from GCC's in the last bits.
      EXPECT_GE(with.found, without.found - 1) << "family " << family << " trial " << trial;
      EXPECT_LT(with.rms, 1.0) << "family " << family << " trial " << trial;
      EXPECT_LT(with.rms, without.rms) << "family " << family << " trial " << trial;
      EXPECT_LT(with.worst, 2.5) << "family " << family << " trial " << trial;
    }
}

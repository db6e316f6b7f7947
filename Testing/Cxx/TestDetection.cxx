// 2D fiducial detection (Docs/Algorithms.md oracles 2.a, 2.b) on analytic sphere projections,
// and on full simulated fluoroscopy with anatomy behind the frame.
#include "Core/Error.h"
#include "Detection/FiducialDetector.h"
#include "Detection/SphereFitKernels.h"
#include "Geometry/ImageLevels.h"
#include "Simulation/FrameProjector.h"
#include "TestPoseSupport.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

using namespace mtfn;

namespace {

struct View {
  cv::Mat L;
  std::vector<Vec2> truth; ///< projections of the sphere centres in the image
  double dMin, dMax;       ///< expected diameters (px)
};

/// Only the aluminium spheres, exact chords, plus Gaussian noise of 2% of the peak.
View sphereView(std::mt19937_64& rng, const Mat4& T) {
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  FrameMaterials m;
  m.plates = m.coils = false;
  View v;
  v.L = frameLineIntegral(f, cam, T, m);
  double peak;
  cv::minMaxLoc(v.L, nullptr, &peak);
  cv::Mat noise(v.L.size(), CV_32F);
  cv::theRNG().state = rng();
  cv::randn(noise, 0, 0.02 * peak);
  v.L += noise;
  v.dMin = 1e9;
  v.dMax = 0;
  for (const auto& fid : f.fiducials) {
    const Vec3 x = transformPoint(T, fid.center);
    const double d = fid.diameter * cam.focalLengthPx().x() / x.z();
    v.dMin = std::min(v.dMin, d);
    v.dMax = std::max(v.dMax, d);
    v.truth.push_back(cam.project(x));
  }
  return v;
}

/// Truth points whose blob is isolated: at least 1.3 diameters from any other, so that
/// smoothing does not merge them (merged pairs are dropped, as they should be).
std::vector<Vec2> isolated(const View& v) {
  std::vector<Vec2> out;
  for (size_t i = 0; i < v.truth.size(); ++i) {
    bool alone = true;
    for (size_t j = 0; j < v.truth.size(); ++j)
      if (i != j && (v.truth[i] - v.truth[j]).norm() < 1.3 * v.dMax) alone = false;
    if (alone) out.push_back(v.truth[i]);
  }
  return out;
}

} // namespace

TEST(Detection, AllSpheresFoundToATenthOfAPixel) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const View v = sphereView(rng, test::randomView(rng, 10, 20));
    FiducialDetectionOptions o;
    o.minDiameterPx = 0.9 * v.dMin;
    o.maxDiameterPx = 1.1 * v.dMax;
    const auto dets = detectFiducials(v.L, o);
    const std::vector<Vec2> expect = isolated(v);
    ASSERT_GE(expect.size(), 8u);
    double sq = 0;
    int found = 0;
    for (const Vec2& t : expect) {
      double best = 1e9;
      for (const auto& d : dets) best = std::min(best, (d.uv - t).norm());
      if (best < 2) {
        ++found;
        sq += best * best;
      }
    }
    EXPECT_EQ(found, static_cast<int>(expect.size())) << "trial " << trial;

    EXPECT_LT(std::sqrt(sq / found), 0.1) << "trial " << trial;
    // No false positives: nothing is detected away from the spheres (a pair of touching
    // blobs may leave one detection between them, which matching then rejects).
    for (const auto& d : dets) {
      double best = 1e9;
      for (const Vec2& t : v.truth) best = std::min(best, (d.uv - t).norm());
      EXPECT_LT(best, v.dMax) << "a detection at " << d.uv.transpose() << " is no sphere";
    }
    // Apparent diameters of the isolated spheres from the second moment: within 10%.
    for (const Vec2& t : expect)
      for (const auto& d : dets)
        if ((d.uv - t).norm() < 2) {
          EXPECT_GT(d.diameterPx, 0.9 * v.dMin);
          EXPECT_LT(d.diameterPx, 1.1 * v.dMax);
        }
  }
}

TEST(Detection, WrongSizedBlobsAreRejected) {
  std::mt19937_64 rng(22);
  View v = sphereView(rng, test::randomView(rng, 5, 10));
  double peak;
  cv::minMaxLoc(v.L, nullptr, &peak);
  // Five blobs: three much larger, two much smaller than a sphere, away from the spheres.
  const std::vector<std::pair<Vec2, double>> blobs = {
      {{120, 120}, 3.0}, {{900, 150}, 3.5}, {{130, 880}, 2.8}, {{880, 880}, 0.25}, {{500, 80}, 0.2}};
  for (const auto& [c, scale] : blobs) {
    const double r = 0.5 * scale * v.dMax;
    cv::circle(v.L, cv::Point(int(c.x()), int(c.y())), std::max(1, int(r)), cv::Scalar(peak * 0.8), cv::FILLED);
  }
  FiducialDetectionOptions o;
  o.minDiameterPx = 0.9 * v.dMin;
  o.maxDiameterPx = 1.1 * v.dMax;
  for (const auto& d : detectFiducials(v.L, o)) {
    for (const auto& b : blobs)
      EXPECT_GT((d.uv - b.first).norm(), 10.0) << "blob at " << b.first.transpose() << " accepted";
  }
}

TEST(Detection, RefusesBadInput) {
  EXPECT_THROW(detectFiducials(cv::Mat(10, 10, CV_8U)), InputError);
  FiducialDetectionOptions o;
  o.minDiameterPx = 10;
  o.maxDiameterPx = 5;
  EXPECT_THROW(detectFiducials(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), o), InputError);
  EXPECT_TRUE(detectFiducials(cv::Mat(64, 64, CV_32F, cv::Scalar(0))).empty()); // flat: nothing
}

TEST(Detection, LevelsAverageBlocks) {
  cv::Mat a(5, 7, CV_32F);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 7; ++c) a.at<float>(r, c) = float(10 * r + c);
  const cv::Mat b = downsampleLevel(a, 2);
  ASSERT_EQ(b.size(), cv::Size(3, 2));
  EXPECT_FLOAT_EQ(b.at<float>(0, 0), (0 + 1 + 10 + 11) / 4.0f);
  EXPECT_FLOAT_EQ(b.at<float>(1, 2), (24 + 25 + 34 + 35) / 4.0f);
}

// The sphere fit's float-lane kernels (SSE2, and AVX2 where the CPU has it) against the
// normal equations written out in double: same H and g to float accuracy, padding ignored.
TEST(Detection, SphereFitKernelsMatchTheDoubleNormalEquations) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 0.02);
  const double e = 0.2, R0 = 12;
  std::vector<float> u, v, val;
  for (int y = -18; y <= 18; ++y)
    for (int x = -18; x <= 18; ++x) {
      if (x * x + y * y > 18 * 18) continue;
      const double t2 = (x * x + y * y) / (R0 * R0);
      const double sphere = t2 < 1 ? 0.25 * (std::sqrt(1 - t2 + e * e) - e) : 0.0;
      const double step = x > 9 ? 0.3 : 0.0; // a bone edge: outliers for the robust weights
      u.push_back(float(x));
      v.push_back(float(y));
      val.push_back(float(sphere + 0.1 + step + noise(rng)));
    }
  const size_t n = val.size();
  const size_t padded = (n + sphere_fit::kPad - 1) / sphere_fit::kPad * sphere_fit::kPad;
  std::vector<float> valid(n, 1.0f), w(padded);
  for (std::vector<float>* a : {&u, &v, &val, &valid}) a->resize(padded, 0.0f);
  const sphere_fit::Pixels px{u.data(), v.data(), val.data(), valid.data(), w.data(), padded};
  const double q[7] = {0.4, -0.3, 11.5, 0.23, 0.11, 0.001, -0.002}; // near the truth
  const double ics = 1 / (2.4 * 0.02);
  for (bool tukey : {false, true}) {
    double Href[7][7] = {}, gref[7] = {};
    for (size_t i = 0; i < n; ++i) {
      const double du = u[i] - q[0], dv = v[i] - q[1], t2 = (du * du + dv * dv) / (q[2] * q[2]);
      const bool inside = t2 < 1;
      const double s = inside ? std::sqrt(1 - t2 + e * e) : 0.0;
      const double res = val[i] - ((inside ? q[3] * (s - e) : 0.0) + q[4] + q[5] * u[i] + q[6] * v[i]);
      const double r = res * ics;
      const double wi = tukey ? (std::abs(r) < 1 ? (1 - r * r) * (1 - r * r) : 0.0) : 1 / (1 + r * r);
      double J[7] = {0, 0, 0, 0, 1, u[i], v[i]};
      if (inside) {
        J[0] = q[3] * du / (q[2] * q[2] * s);
        J[1] = q[3] * dv / (q[2] * q[2] * s);
        J[2] = q[3] * t2 / (q[2] * s);
        J[3] = s - e;
      }
      for (int a = 0; a < 7; ++a) {
        for (int b = a; b < 7; ++b) Href[a][b] += wi * J[a] * J[b];
        gref[a] += wi * J[a] * res;
      }
    }
    std::vector<bool> kernels{false};
    if (sphere_fit::avx2Available()) kernels.push_back(true);
    for (bool avx2 : kernels) {
      double H[7][7], g[7];
      (avx2 ? sphere_fit::normalEquationsAVX2 : sphere_fit::normalEquationsSSE2)(px, q, e, ics, tukey, H, g);
      for (int a = 0; a < 7; ++a) {
        for (int b = a; b < 7; ++b)
          EXPECT_NEAR(H[a][b], Href[a][b], 1e-4 * std::sqrt(Href[a][a] * Href[b][b]) + 1e-9)
              << "H(" << a << "," << b << ") tukey " << tukey << " avx2 " << avx2;
        EXPECT_NEAR(g[a], gref[a], 1e-4 * std::sqrt(Href[a][a] * n) * 0.02 + 1e-9) << "g(" << a << ") tukey " << tukey;
      }
      for (size_t i = n; i < padded; ++i) EXPECT_EQ(w[i], 0.0f); // padding carries no weight
    }
  }
}

// Registration metrics (Docs/Algorithms.md §14 oracles 14.a-14.d) and `mtfn evaluate`.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "Registration/Metrics.h"
#include "TestSupport.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace mtfn {
namespace {

const CArmCamera kCam(256, 256, 1000.0, Vec2(1.16, 1.16));

Mat4 rotZ(double deg) {
  const double a = deg * M_PI / 180;
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return makeRigid(R, Vec3::Zero());
}

TEST(RegistrationMetrics, IdentityGivesZeros) { // 14.a
  const Mat4 G = makeRigid(rotZ(20).topLeftCorner<3, 3>(), Vec3(5, -3, 600));
  const std::vector<Vec3> t = {{0, 0, 0}, {30, -20, 10}, {-40, 15, 60}};
  EXPECT_EQ(meanTargetRegistrationError(t, G, G), 0);
  EXPECT_EQ(meanProjectionDistance(t, G, G, kCam), 0);
  EXPECT_NEAR(meanReprojectionDistance(t, G, G), 0, 1e-9);
  EXPECT_NEAR(rotationErrorDeg(G, G), 0, 1e-9);
  EXPECT_EQ(translationErrorMm(G, G), 0);
  const RegistrationMetrics m = evaluateRegistration(t, kCam, G, G, G, G);
  ASSERT_TRUE(m.mPD && m.mTRE && m.mRPD && m.success && m.carmRotationErrorDeg && m.carmTranslationErrorMm);
  EXPECT_TRUE(*m.success);
  EXPECT_EQ(m.nTargets, 3);
}

TEST(RegistrationMetrics, DepthTranslationLeavesReprojectionDistanceZero) { // 14.b
  const double z = 600, d = 12, a = 25;
  const Mat4 G = makeTranslation(Vec3(0, 0, z));
  const Mat4 T = makeTranslation(Vec3(0, 0, d)) * G;
  const std::vector<Vec3> t = {{a, 0, 0}};
  EXPECT_NEAR(meanTargetRegistrationError(t, G, T), d, 1e-12);
  // (a,0,z) to the ray through (a,0,z+d): a d / sqrt(a^2 + (z+d)^2), small next to d
  EXPECT_NEAR(meanReprojectionDistance(t, G, T), a * d / std::hypot(a, z + d), 1e-9);
  EXPECT_NEAR(meanReprojectionDistance({{0, 0, 0}}, G, T), 0, 1e-12);
  // moved along its own ray: the same projection, mRPD = 0, mTRE = the shift
  const Vec3 ray = Vec3(a, 0, z).normalized();
  const Mat4 alongRay = makeTranslation(d * ray) * G;
  EXPECT_NEAR(meanReprojectionDistance(t, G, alongRay), 0, 1e-9);
  EXPECT_NEAR(meanProjectionDistance(t, G, alongRay, kCam), 0, 1e-9);
  EXPECT_NEAR(meanTargetRegistrationError(t, G, alongRay), d, 1e-9);
  EXPECT_NEAR(meanProjectionDistance(t, G, T, kCam), 1000 * a * (1 / z - 1 / (z + d)), 1e-9);
  EXPECT_NEAR(meanProjectionDistance({{0, 0, 0}}, G, T, kCam), 0, 1e-12); // on the principal ray
}

TEST(RegistrationMetrics, InPlaneTranslation) { // 14.c
  const double z = 600, d = 4;
  const Mat4 G = makeTranslation(Vec3(0, 0, z));
  const Mat4 T = makeTranslation(Vec3(d, 0, 0)) * G;
  const std::vector<Vec3> t = {{0, 0, 0}};
  EXPECT_NEAR(meanTargetRegistrationError(t, G, T), d, 1e-12);
  EXPECT_NEAR(meanProjectionDistance(t, G, T, kCam), d * 1000 / z, 1e-9);
  // distance from (0,0,z) to the ray through (d,0,z): z d / sqrt(d^2 + z^2) (~ d)
  EXPECT_NEAR(meanReprojectionDistance(t, G, T), z * d / std::hypot(d, z), 1e-9);
}

TEST(RegistrationMetrics, HandComputationThreePoints) { // 14.d
  const Mat4 G = makeTranslation(Vec3(0, 0, 500));
  const Mat4 T = rotZ(90) * G; // Source-frame rotation of 90 deg about the principal ray
  const std::vector<Vec3> t = {{10, 0, 0}, {0, 10, 0}, {0, 0, 0}};
  // T p: (0,10,500), (-10,0,500), (0,0,500); G p: (10,0,500), (0,10,500), (0,0,500)
  EXPECT_NEAR(meanTargetRegistrationError(t, G, T), 2 * std::sqrt(200.0) / 3, 1e-9);
  // detector plane at SID 1000 = 2x: (0,20) vs (20,0) -> 20 sqrt 2, twice, then 0
  EXPECT_NEAR(meanProjectionDistance(t, G, T, kCam), 40 * std::sqrt(2.0) / 3, 1e-9);
  // |g|^2 - (d.g)^2 with d = Tp/|Tp|: 250100 - 250000^2 / 250100 for the first two
  const double rpd = std::sqrt(250100.0 - 250000.0 * 250000.0 / 250100.0);
  EXPECT_NEAR(meanReprojectionDistance(t, G, T), 2 * rpd / 3, 1e-9);
  EXPECT_NEAR(rotationErrorDeg(G, T), 90, 1e-9);
  EXPECT_NEAR(translationErrorMm(G, makeTranslation(Vec3(3, 4, 0)) * G), 5, 1e-12);
}

TEST(RegistrationMetrics, MissingInputsAreOmittedOrRefused) {
  const Mat4 G = makeTranslation(Vec3(0, 0, 500));
  const RegistrationMetrics m = evaluateRegistration({}, kCam, G, G, G, std::nullopt);
  EXPECT_FALSE(m.mPD || m.mTRE || m.mRPD || m.success || m.carmRotationErrorDeg);
  EXPECT_EQ(m.nTargets, 0);
  EXPECT_THROW(meanTargetRegistrationError({}, G, G), InputError);
  Mat4 bad = G;
  bad(0, 0) = 2;
  EXPECT_THROW(meanProjectionDistance({{0, 0, 0}}, G, bad, kCam), InputError);
  EXPECT_THROW(meanProjectionDistance({{0, 0, 0}}, G, makeTranslation(Vec3(0, 0, -500)), kCam), InputError);
}

TEST(RegistrationMetrics, EvaluateCommand) {
  test::TempDir tmp;
  ASSERT_EQ(test::runCli("phantom torso --size 30 24 30 --spacing 10 10 12 --supersampling 1 -o " + tmp.file("t.nrrd"))
                .exitCode,
            0);
  const std::string dir = tmp.file("case");
  ASSERT_EQ(test::runCli("simulate --ct " + tmp.file("t.nrrd") + " --out " + dir +
                         " --width 64 --height 64 --pixel-spacing 4.5")
                .exitCode,
            0);
  const CaseTruth truth = readTruth(dir + "/truth.json");
  const size_t nTargets = readTargets(dir + "/targets.csv").size();
  ASSERT_GT(nTargets, 0u);

  RegistrationResult r;
  r.method = RegistrationMethod::Ours;
  r.PatientToSource = truth.PatientToSource;
  r.FGToSource = truth.FGToSource;
  writeResult(r, tmp.file("exact.json"));
  auto e = test::runCli("evaluate " + dir + " " + tmp.file("exact.json"));
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const auto j = nlohmann::json::parse(e.out);
  for (const char* k : {"mTRE_mm", "mPD_mm", "mRPD_mm", "carm_rotation_error_deg", "carm_translation_error_mm"})
    EXPECT_NEAR(j.at(k).get<double>(), 0, 1e-6) << k;
  EXPECT_TRUE(j.at("success").get<bool>());
  EXPECT_EQ(j.at("n_targets").get<size_t>(), nTargets);
  EXPECT_EQ(j.size(), 7u) << e.out;

  // 4 mm off along Source x: mTRE = 4 exactly, mPD = 4 SID / z > 5 mm -> no success.
  r.PatientToSource = makeTranslation(Vec3(4, 0, 0)) * truth.PatientToSource;
  r.FGToSource.reset();
  writeResult(r, tmp.file("off.json"));
  e = test::runCli("evaluate " + dir + " " + tmp.file("off.json"));
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const auto k = nlohmann::json::parse(e.out);
  EXPECT_NEAR(k.at("mTRE_mm").get<double>(), 4, 1e-9);
  EXPECT_GT(k.at("mPD_mm").get<double>(), 4);
  EXPECT_FALSE(k.contains("carm_rotation_error_deg")); // no FGToSource in the result
  EXPECT_EQ(k.size(), 5u) << e.out;

  EXPECT_EQ(test::runCli("evaluate " + dir).exitCode, 1); // result missing
  EXPECT_EQ(test::runCli("evaluate " + dir + " " + tmp.file("none.json")).exitCode, 1);
  std::filesystem::remove(dir + "/truth.json");
  e = test::runCli("evaluate " + dir + " " + tmp.file("exact.json"));
  EXPECT_EQ(e.exitCode, 2);
  EXPECT_NE(e.err.find("truth.json"), std::string::npos) << e.err;
  EXPECT_TRUE(e.out.empty());
}

} // namespace
} // namespace mtfn

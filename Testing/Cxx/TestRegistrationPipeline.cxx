// The two-level fluoroscopy-to-CT registration (Docs/Algorithms.md §12) and `mtfn register`.
#include "Core/Error.h"
#include "DRR/LevelVolumes.h"
#include "DRR/RayCaster.h"
#include "Geometry/CArmPose.h"
#include "Geometry/RigidTransform.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Registration/CaseRegistration.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/Metrics.h"
#include "Similarity/ImageSimilarity.h"
#include "Simulation/FluoroSimulator.h"
#include "TestRegistrationSupport.h"
#include "TestSupport.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <random>

namespace mtfn {
namespace {

using test::runCli;

/// A small simulated torso case, made once for the tests of this file.
class RegistrationTorsoCase : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    const auto p = runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp_->file("torso.nrrd"));
    ASSERT_EQ(p.exitCode, 0) << p.err;
    const auto s = runCli("simulate --ct " + tmp_->file("torso.nrrd") + " --out " + caseDir() +
                          " --width 1017 --height 1017 --pixel-spacing 0.29 --init-error-mm 4 --init-error-deg 2");
    ASSERT_EQ(s.exitCode, 0) << s.err;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static std::string caseDir() { return tmp_->file("case"); }
  static test::TempDir* tmp_;
};
test::TempDir* RegistrationTorsoCase::tmp_ = nullptr;

TEST_F(RegistrationTorsoCase, OursRegistersTheSimulatedCase) {
  const std::string out = tmp_->file("ours.json");
  const std::string corr = tmp_->file("correction.json");
  const auto r = runCli("register " + caseDir() + " --method ours --json --out " + out + " --save-correction " + corr);
  ASSERT_TRUE(r.exitCode == 0 || r.exitCode == 4) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("method"), "ours");
  EXPECT_NE(j.at("status"), "fallback_naive") << r.err;
  const RegistrationResult res = readResult(out);
  ASSERT_TRUE(res.PatientToSource && res.FGToSource && res.similarityCost && res.evaluations);
  for (const char* k : {"coarse", "fine", "total"}) EXPECT_TRUE(res.seconds.count(k)) << k;

  const auto e = runCli("evaluate " + caseDir() + " " + out);
  ASSERT_EQ(e.exitCode, 0) << e.err;
  const auto m = nlohmann::json::parse(e.out);
  std::cout << "ours: " << e.out << "evaluations " << *res.evaluations << ", seconds " << res.seconds.at("total")
            << "\n";
  // Where the similarity puts the optimum: the level-4 PGNCC at the truth and at the result.
  const EvaluationCase c = readCase(caseDir());
  const VolumeF ct = readVolume(c.ctPath);
  const LevelVolumes vols(ct, c.carm.camera(), 600, {4});
  PatchGradNccOptions po;
  po.patchRadius = 10;
  const PatchGradNcc metric(fixedImageAtLevel(c.fluoroLineIntegral, 4), po);
  const auto cost = [&](const Mat4& pose) {
    return metric.cost(castDrr(vols.volume(4), vols.camera(4), pose, vols.castOptions(4)));
  };
  const double atTruth = cost(c.truth->PatientToSource), atResult = cost(*res.PatientToSource);
  std::cout << "level-4 PGNCC (unmasked) at the truth " << atTruth << ", at the result " << atResult << "\n";
  // Measured (2026-12-13): mPD 7.9 mm at the start (pose-only with init.json), 0.32 mm after
  // ours with the frame masked (1.35 mm before masked pixels were kept out of the PGNCC
  // patches); on this coarse 3.2 mm CT the similarity's optimum itself lies ~0.3 mm off (the
  // cost at the truth is not lower than at the result), so the bound leaves room for that.
  EXPECT_LT(m.at("mPD_mm").get<double>(), 1.0);
  const Mat4 start = *res.FGToSource * c.initPatientToFG; // ours' initial pose
  EXPECT_LT(m.at("mPD_mm").get<double>(),
            0.5 * meanProjectionDistance(c.targets, c.truth->PatientToSource, start, c.carm.camera()));
  EXPECT_TRUE(m.at("success").get<bool>());

  // The correction estimated from this result, applied by pose-only to the same image
  // (the same PnP pose), gives back this result's pose.
  const auto self = runCli("register " + caseDir() + " --method pose-only --correction " + corr + " --out " +
                           tmp_->file("po-self.json"));
  ASSERT_TRUE(self.exitCode == 0 || self.exitCode == 4) << self.err;
  EXPECT_LT((*readResult(tmp_->file("po-self.json")).PatientToSource - *res.PatientToSource).norm(), 1e-9);
}

// The quality report: a start two vertebrae (80 mm) along the spine from the truth ends on
// the wrong level, at a final cost above the suspect threshold (measured 0.386 against 0.35;
// the right result 0.24): the result is flagged, exit code 4. The threshold follows the
// weighting.
TEST_F(RegistrationTorsoCase, AWrongLevelResultIsFlaggedSuspect) {
  const EvaluationCase c = readCase(caseDir());
  const std::string moved = tmp_->file("moved");
  std::filesystem::copy(caseDir(), moved, std::filesystem::copy_options::recursive);
  writeInitPose(c.initPatientToFG * makeTranslation(Vec3(0, 0, 80)), moved + "/init.json"); // Patient z: head-feet
  const auto r = runCli("register " + moved + " --method ours --json --out " + tmp_->file("moved.json"));
  EXPECT_EQ(r.exitCode, 4) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("status"), "flagged");
  const auto flags = j.at("flags").get<std::vector<std::string>>();
  EXPECT_NE(std::find(flags.begin(), flags.end(), "registration_suspect"), flags.end()) << r.out;
  const auto e = runCli("evaluate " + moved + " " + tmp_->file("moved.json"));
  ASSERT_EQ(e.exitCode, 0) << e.err;
  EXPECT_GT(nlohmann::json::parse(e.out).at("mPD_mm").get<double>(), 5.0) << "the flag must mark a failure here";

  CaseRegistrationOptions o;
  EXPECT_EQ(suspectCostThreshold(o), 0.35);
  o.intensity.fineWeighting = FluoroCTRegistrationOptions::Weighting::Uniform;
  EXPECT_EQ(suspectCostThreshold(o), 0.95);
  o.suspectCost = 0.5;
  EXPECT_EQ(suspectCostThreshold(o), 0.5);
}

// mtfn bench register --json prints one line with the keys of Docs/Formats.md "Benchmark JSON lines" (figures are
// not checked, only that the run registered: mPD well inside success).
TEST_F(RegistrationTorsoCase, BenchRegisterJsonLine) {
  const auto b = runCli("bench register --json --runs 1 --ct " + tmp_->file("torso.nrrd"));
  ASSERT_EQ(b.exitCode, 0) << b.err;
  const auto j = nlohmann::json::parse(b.out);
  for (const char* k : {"name", "impl", "threads", "median_ms", "p90_ms", "peak_rss_mb", "detector", "evaluations",
                        "mPD_mm", "coarse_ms", "fine_ms", "pose_ms", "prepare_ms"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j.at("name"), "register");
  EXPECT_EQ(j.at("detector"), nlohmann::json::array({1017, 1017}));
  EXPECT_GT(j.at("evaluations").get<double>(), 0);
  EXPECT_LT(j.at("mPD_mm").get<double>(), 2.0) << b.err;
  EXPECT_EQ(runCli("bench register --runs 0 --ct " + tmp_->file("torso.nrrd")).exitCode, 2);
}

TEST_F(RegistrationTorsoCase, PoseOnlyAndBadInput) {
  const EvaluationCase c = readCase(caseDir());
  // pose-only with the case's own init as the correction: PnP pose x init, no intensity step
  const std::string corr = tmp_->file("corr.json");
  writeInitPose(c.initPatientToFG, corr);
  const auto p =
      runCli("register " + caseDir() + " --method pose-only --correction " + corr + " --out " + tmp_->file("po.json"));
  ASSERT_TRUE(p.exitCode == 0 || p.exitCode == 4) << p.err;
  const RegistrationResult po = readResult(tmp_->file("po.json"));
  ASSERT_TRUE(po.PatientToSource && po.FGToSource);
  EXPECT_FALSE(po.similarityCost);
  EXPECT_LT((*po.PatientToSource - *po.FGToSource * c.initPatientToFG).norm(), 1e-9);
  EXPECT_EQ(runCli("register " + caseDir() + " --method pose-only").exitCode, 1); // no correction
  EXPECT_EQ(runCli("register " + caseDir() + " --method other").exitCode, 1);

  // a NaN in init.json
  const std::string bad = tmp_->file("bad");
  std::filesystem::copy(caseDir(), bad, std::filesystem::copy_options::recursive);
  std::ofstream(bad + "/init.json")
      << R"({"format": "mtfn-init/1", "PatientToFG": [[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})";
  const auto n = runCli("register " + bad + " --method ours --out " + tmp_->file("nan.json"));
  EXPECT_EQ(n.exitCode, 2) << n.err;
  EXPECT_NE(n.err.find("init.json"), std::string::npos) << n.err;

  // init.json placing the CT 3 m to the side: the DRR is empty -> exit 2, clear message
  writeInitPose(makeTranslation(Vec3(3000, 0, 0)) * c.initPatientToFG, bad + "/init.json");
  const auto far = runCli("register " + bad + " --method ours --out " + tmp_->file("far.json"));
  EXPECT_EQ(far.exitCode, 2) << far.err;
  EXPECT_NE(far.err.find("does not overlap"), std::string::npos) << far.err;
  // an image whose size differs from carm.json
  CArmSpec carm = readCArm(bad + "/carm.json");
  carm.width += 1;
  writeCArm(carm, bad + "/carm.json");
  EXPECT_EQ(runCli("register " + bad + " --method naive --out " + tmp_->file("size.json")).exitCode, 2);

  // the CT far outside the view: the engine refuses with a clear message
  const VolumeF ct = readVolume(c.ctPath);
  const CArmCamera cam = c.carm.camera();
  const LevelVolumes vols(ct, cam, 600, {8, 4});
  const Mat4 away = makeTranslation(Vec3(2000, 0, 0)) * c.truth->PatientToSource;
  try {
    registerFluoroToCT(c.fluoroLineIntegral, vols, ct.center(), away);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not overlap"), std::string::npos) << e.what();
  }
  // a fixed image of the wrong size
  EXPECT_THROW(registerFluoroToCT(cv::Mat::zeros(100, 100, CV_32F), vols, ct.center(), c.truth->PatientToSource),
               InputError);
}

/// The real CT: an AP view of the CT centre, fixed = the full-resolution DRR at the truth.
struct RealCTView {
  VolumeF ct;
  CArmCamera cam{256, 256, 1000.0, Vec2(1.16, 1.16)};
  Mat4 truth;
  cv::Mat fixed;
  std::vector<Vec3> targets;
  explicit RealCTView(const std::string& path) : ct(readVolume(path)) {
    truth = invertRigid(sourceToLPSFromAngles(0, 0, 600, ct.center()));
    fixed = castDrr(AttenuationVolume::fromCT(ct), cam, truth);
    for (int dx : {-40, 40})
      for (int dz : {-40, 40}) targets.push_back(ct.center() + Vec3(dx, 0, dz));
    targets.push_back(ct.center());
  }
};

Mat4 perturb(const Mat4& pose, const Vec3& centrePatient, const Vec6& delta) {
  return PoseParameterization(pose, centrePatient, PoseParameterKind::RotationVector).patientToSource(delta);
}

TEST(RegistrationPipeline, RealCTCostMinimumAtTruth) {
  MTFN_REQUIRE_SHARED(path, "ct/totalseg_example_ct_sm.nii.gz");
  const RealCTView v(path);
  const LevelVolumes vols(v.ct, v.cam, 600, {4});
  using Weighting = PatchGradNccOptions::PatchWeighting;
  for (Weighting weighting : {Weighting::Uniform, Weighting::MovingSignal}) { // xreg's and the registration's
    PatchGradNccOptions po;
    po.patchRadius = 10;
    po.weighting = weighting;
    const PatchGradNcc metric(fixedImageAtLevel(v.fixed, 4), po);
    const auto cost = [&](const Mat4& pose) {
      return metric.cost(castDrr(vols.volume(4), vols.camera(4), pose, vols.castOptions(4)));
    };
    const double c0 = cost(v.truth);
    const double deg = M_PI / 180;
    for (int axis = 0; axis < 6; ++axis)
      for (double sign : {-1.0, 1.0}) {
        Vec6 d = Vec6::Zero();
        d[axis] = sign * (axis < 3 ? 1 * deg : 2.0);
        const double c = cost(perturb(v.truth, v.ct.center(), d));
        EXPECT_LT(c0, c) << patchWeightingName(weighting) << ": axis " << axis << " sign " << sign;
      }
  }
}

TEST(RegistrationPipeline, RealCTFromPerturbedStart) {
  MTFN_REQUIRE_SHARED(path, "ct/totalseg_example_ct_sm.nii.gz");
  const RealCTView v(path);
  const LevelVolumes vols(v.ct, v.cam, 600, {8, 4});
  const double deg = M_PI / 180;
  Vec6 d;
  d << 1.2 * deg, -1.0 * deg, 1.1 * deg, 2.5, -2.0, 2.2; // |t| = 3.9 mm, |w| = 1.9 deg
  const Mat4 init = perturb(v.truth, v.ct.center(), d);
  const FluoroCTRegistrationResult r = registerFluoroToCT(v.fixed, vols, v.ct.center(), init);
  const double mpd0 = meanProjectionDistance(v.targets, v.truth, init, v.cam);
  const double mpd = meanProjectionDistance(v.targets, v.truth, r.patientToSource, v.cam);
  std::cout << "real CT: mPD " << mpd0 << " -> " << mpd << " mm, mTRE "
            << meanTargetRegistrationError(v.targets, v.truth, r.patientToSource) << " mm, cost " << r.initialCost
            << " -> " << r.cost << ", evaluations " << r.coarseEvaluations << " + " << r.fineEvaluations << ", "
            << r.totalSeconds << " s\n";
  EXPECT_LT(mpd, 0.5);
  EXPECT_LT(r.cost, r.initialCost);
}

} // namespace
} // namespace mtfn

namespace mtfn {
namespace {

// At 256 x 256 px of 1.16 mm the frame's 4 mm spheres are too small for the fiducial
// detector (measured: 0 of 19 matched), so PnP throws and `ours` falls back to the naive
// start: status "fallback_naive", flag "pose_failed", exit code 4, and still a pose.
TEST(RegistrationPipeline, OursFallsBackToNaiveWhenPoseFails) {
  test::TempDir tmp;
  ASSERT_EQ(runCli("phantom torso --size 92 70 100 --spacing 3.2 3.2 4 -o " + tmp.file("t.nrrd")).exitCode, 0);
  const std::string dir = tmp.file("case");
  ASSERT_EQ(runCli("simulate --ct " + tmp.file("t.nrrd") + " --out " + dir +
                   " --width 256 --height 256 --pixel-spacing 1.16 --init-error-mm 4 --init-error-deg 2")
                .exitCode,
            0);
  const auto r = runCli("register " + dir + " --method ours --json --out " + tmp.file("r.json"));
  ASSERT_EQ(r.exitCode, 4) << r.err;
  const auto j = nlohmann::json::parse(r.out); // stdout is one JSON object
  EXPECT_EQ(j.at("status"), "fallback_naive");
  EXPECT_EQ(j.at("flags"), nlohmann::json::array({"pose_failed"}));
  const RegistrationResult res = readResult(tmp.file("r.json"));
  EXPECT_EQ(res.status, RegistrationStatus::FallbackNaive);
  ASSERT_TRUE(res.PatientToSource && res.evaluations);
  EXPECT_FALSE(res.FGToSource);
  const auto e = runCli("evaluate " + dir + " " + tmp.file("r.json"));
  ASSERT_EQ(e.exitCode, 0) << e.err;
  std::cout << "fallback naive: " << e.out;
  // the simulated patient lies at the isocentre, so the nominal start is close
  EXPECT_TRUE(nlohmann::json::parse(e.out).at("success").get<bool>());
}

// 12.b: the same seed gives a bit-identical result.
TEST(RegistrationPipeline, SameSeedSameResult) {
  MTFN_REQUIRE_SHARED(path, "ct/totalseg_example_ct_sm.nii.gz");
  const RealCTView v(path);
  const LevelVolumes vols(v.ct, v.cam, 600, {8, 4});
  Vec6 d;
  d << 0.02, -0.01, 0.015, 3, -2, 1;
  const Mat4 init = perturb(v.truth, v.ct.center(), d);
  FluoroCTRegistrationOptions o;
  o.seed = 7;
  const FluoroCTRegistrationResult a = registerFluoroToCT(v.fixed, vols, v.ct.center(), init, o);
  o.threads = 1; // thread count does not change the result either
  const FluoroCTRegistrationResult b = registerFluoroToCT(v.fixed, vols, v.ct.center(), init, o);
  EXPECT_EQ(a.patientToSource, b.patientToSource);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.evaluations(), b.evaluations());
}

// Oracle 12.c: stage 2 starts exactly where stage 1 ended. Its first cost (in the frame
// recomputed at the stage-1 pose) equals that pose's level-4 cost evaluated on its own,
// with the same mask, to 1e-12: a frame-recomputation error would move the start.
TEST(RegistrationPipeline, Oracle12cLevelHandoff) {
  MTFN_REQUIRE_SHARED(path, "ct/totalseg_example_ct_sm.nii.gz");
  const RealCTView v(path);
  const LevelVolumes vols(v.ct, v.cam, 600, {8, 4});
  Vec6 d;
  d << 0.03, 0.01, -0.02, -2, 3, 4;
  const Mat4 init = perturb(v.truth, v.ct.center(), d);
  FluoroCTRegistrationOptions o;
  o.mask = cv::Mat(v.fixed.size(), CV_8UC1, cv::Scalar(255));
  cv::circle(o.mask, {v.fixed.cols / 3, v.fixed.rows / 2}, v.fixed.cols / 8, cv::Scalar(0), cv::FILLED);
  o.fineMaxEvaluations = 20;
  const FluoroCTRegistrationResult r = registerFluoroToCT(v.fixed, vols, v.ct.center(), init, o);
  ASSERT_NE(r.coarsePatientToSource, init) << "stage 1 did not move: the handoff would be trivial";

  // The fine level's cost at a pose, nothing optimised.
  const auto costAt = [&](const Mat4& pose) {
    return registrationCostAt(v.fixed, vols, pose, RegistrationStage::Fine, o);
  };
  const double independent = costAt(r.coarsePatientToSource);
  EXPECT_NEAR(r.fineStartCost, independent, 1e-12);
  // The recorded final pose is where the final cost was measured.
  EXPECT_NEAR(costAt(r.patientToSource), r.cost, 1e-12);
}

} // namespace
} // namespace mtfn

namespace mtfn {
namespace {


// Oracle 12.a: self-registration over 100 trials. Start = G moved by a uniform random
// rotation of up to 10 deg and translation of up to 20 mm (each direction uniform on the
// sphere, each size uniform). Success (mPD < 5 mm) in >= 95 of 100, median mTRE < 1 mm.
// Not the defaults: the CMA-ES spread is sized from that initial error, as the pipeline sizes
// it from PnP's: 4 deg and 6 mm, population 16 (the box, +-4 sigma, covers 10 deg / 20 mm;
// 10 mm and a population of 20 reach the neighbouring vertebrae more often: 94 of 100).
// ~20-35 s of CPU. Measured 2026-12-13 with the defaults (signal-weighted PGNCC, fine radius
// 16): 95 of 100, median mTRE 0.83 mm; every failure one vertebra off, from a start 9-20 mm
// along the spine; successes end at a cost of 0.017-0.024 (fine radius 10: 95, 0.75 mm, failures
// at 0.061-0.075 against 0.030-0.039; uniform weighting: 97, 0.94 mm; uniform in the coarse
// stage only: 97, 0.78 mm). These noise-only self-registrations end far below the 0.35 of the
// case pipeline's registration_suspect, which is calibrated on images with the frame and blur.
TEST(RegistrationPipeline, Oracle12aSelfRegistrationHundredTrialsSigmaFromTheStartError) {
  const test::SmallTorso v;
  std::vector<Vec3> targets; // a box 80 x 120 mm about the CT centre, and the centre
  for (int dx : {-40, 40})
    for (int dz : {-60, 60}) targets.push_back(v.ct.center() + Vec3(dx, 0, dz));
  targets.push_back(v.ct.center());

  FluoroCTRegistrationOptions o;
  o.coarseSigma << 4 * M_PI / 180, 4 * M_PI / 180, 4 * M_PI / 180, 6, 6, 6;
  o.populationSize = 16;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N;
  const auto direction = [&] {
    Vec3 d(N(rng), N(rng), N(rng));
    return Vec3(d.normalized());
  };
  int successes = 0, checks = 0, switches = 0;
  std::vector<double> mtre, successCosts; // the failures' costs are printed with them
  const int trials = 100;
  for (int t = 0; t < trials; ++t) {
    const cv::Mat fixed = v.fixed(100 + t);
    Vec6 d;
    d.head<3>() = direction() * (10 * M_PI / 180 * U(rng));
    d.tail<3>() = direction() * (20 * U(rng));
    const Mat4 init = perturb(v.G, v.ct.center(), d);
    o.seed = 1 + t;
    const FluoroCTRegistrationResult r = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o);
    const double mpd = meanProjectionDistance(targets, v.G, r.patientToSource, v.cam);
    successes += mpd < 5;
    checks += r.basinChecked;
    switches += r.basinSwitched;
    if (mpd >= 5) // measured: one vertebra (~32 mm) off, from starts nearer it
      std::cout << "trial " << t << " failed: start " << d.head<3>().norm() * 180 / M_PI << " deg / "
                << d.tail<3>().norm() << " mm, mPD " << mpd << " mm, cost " << r.cost << "\n";
    if (mpd < 5) successCosts.push_back(r.cost);
    mtre.push_back(meanTargetRegistrationError(targets, v.G, r.patientToSource));
  }
  std::nth_element(mtre.begin(), mtre.begin() + trials / 2, mtre.end());
  std::cout << "12.a: " << successes << " of " << trials << " succeeded, median mTRE " << mtre[trials / 2]
            << " mm; the basin check ran in " << checks << " and switched in " << switches << "\n";
  if (!successCosts.empty())
    std::cout << "final cost of the successes " << *std::min_element(successCosts.begin(), successCosts.end()) << ".."
              << *std::max_element(successCosts.begin(), successCosts.end()) << "\n";
  EXPECT_GE(successes, 95);
  EXPECT_LT(mtre[trials / 2], 1.0);
}

// Stage 1's basin check: starts 10-16 mm along the spine (Source y), where the neighbouring
// vertebra (~30 mm) competes with the right one. With the check every start registers; where
// the check did not run the result is bit-identical to the run without it, and where it ran
// the plain run had moved more than basinCheckMm and the kept coarse cost is no higher.
TEST(RegistrationPipeline, BasinCheckKeepsTheRightVertebra) {
  const test::SmallTorso v;
  const Vec3 c = v.ct.center();
  int plainFailures = 0, checks = 0;
  for (double along : {10.0, 12.0, 14.0, 16.0, -12.0, -14.0})
    for (std::uint64_t seed : {1, 2}) {
      const cv::Mat fixed = v.fixed(40 + seed);
      Vec6 d;
      d << 2 * M_PI / 180, -1 * M_PI / 180, 1.5 * M_PI / 180, 3, along, -4;
      const Mat4 init = v.moved(d);
      FluoroCTRegistrationOptions o;
      o.coarseSigma << 4 * M_PI / 180, 4 * M_PI / 180, 4 * M_PI / 180, 6, 6, 6; // as oracle 12.a
      o.populationSize = 16;
      o.seed = seed;
      const FluoroCTRegistrationResult checked = registerFluoroToCT(fixed, v.vols, c, init, o);
      o.basinCheckMm = 0;
      const FluoroCTRegistrationResult plain = registerFluoroToCT(fixed, v.vols, c, init, o);
      const double moved = (transformPoint(plain.coarsePatientToSource, c) - transformPoint(init, c)).head<2>().norm();
      SCOPED_TRACE("start " + std::to_string(along) + " mm along the spine, seed " + std::to_string(seed));
      EXPECT_FALSE(plain.basinChecked);
      EXPECT_EQ(checked.basinChecked, moved > 15) << "the plain coarse stage moved " << moved << " mm";
      if (checked.basinChecked) {
        ++checks;
        EXPECT_LE(checked.coarseCost, plain.coarseCost);
        EXPECT_GT(checked.coarseEvaluations, plain.coarseEvaluations);
      } else {
        EXPECT_EQ(checked.patientToSource, plain.patientToSource);
      }
      plainFailures += v.mpd(plain.patientToSource) >= 5;
      EXPECT_LT(v.mpd(checked.patientToSource), 5) << "plain: " << v.mpd(plain.patientToSource) << " mm";
    }
  std::cout << "the basin check ran in " << checks << " of 12; without it " << plainFailures
            << " of 12 ended on a neighbouring vertebra\n";
  // A negative threshold is refused before any work.
  FluoroCTRegistrationOptions bad;
  bad.basinCheckMm = -1;
  EXPECT_THROW(registerFluoroToCT(v.fixed(1), v.vols, c, v.G, bad), InputError);
}

// Stage 0 (translation grid, then a CMA-ES from each of its best, separated points): a
// start 28 mm off along the spine and 10 mm across, beyond CMA-ES's box (+-4 sigma = +-20
// mm), is recovered with the grid and not without it; bad grid options are refused.
TEST(RegistrationPipeline, TranslationSearchRecoversAStartBeyondTheCmaEsBox) {
  const test::SmallTorso v;
  const cv::Mat fixed = v.fixed(5);
  const std::vector<Vec3> targets{v.ct.center(), v.ct.center() + Vec3(0, 0, -60), v.ct.center() + Vec3(0, 0, 60)};
  Vec6 d;
  d << 1.5 * M_PI / 180, -1 * M_PI / 180, 1 * M_PI / 180, 10, 28, 3; // Source x, y (along the spine), depth
  const Mat4 init = perturb(v.G, v.ct.center(), d);

  FluoroCTRegistrationOptions o;
  const FluoroCTRegistrationResult plain = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o);
  o.searchHalfWidthMm = Vec2(20, 35);
  const FluoroCTRegistrationResult searched = registerFluoroToCT(fixed, v.vols, v.ct.center(), init, o);
  const double mpdPlain = meanProjectionDistance(targets, v.G, plain.patientToSource, v.cam);
  const double mpdSearched = meanProjectionDistance(targets, v.G, searched.patientToSource, v.cam);
  std::cout << "start mPD " << meanProjectionDistance(targets, v.G, init, v.cam) << " mm; without the grid " << mpdPlain
            << " mm (cost " << plain.cost << "), with it " << mpdSearched << " mm (cost " << searched.cost << ", "
            << searched.searchEvaluations << " grid + " << searched.coarseEvaluations - searched.searchEvaluations
            << " CMA-ES evaluations, " << searched.coarseStop << ")\n";
  EXPECT_EQ(searched.searchEvaluations, 9 * 15); // +-20 / 5 -> 9 columns, +-35 / 5 -> 15 rows
  EXPECT_LT(mpdSearched, 1.5);
  EXPECT_GT(mpdPlain, 5.0);
  EXPECT_LT(searched.cost, plain.cost);
  // The same seed gives the same result whatever the thread count (12.b with stage 0).
  FluoroCTRegistrationOptions one = o;
  one.threads = 1;
  EXPECT_EQ(registerFluoroToCT(fixed, v.vols, v.ct.center(), init, one).patientToSource, searched.patientToSource);
  // Bad options are refused before any work, not looped on.
  const auto refused = [&](auto edit) {
    FluoroCTRegistrationOptions bad = o;
    edit(bad);
    EXPECT_THROW(registerFluoroToCT(fixed, v.vols, v.ct.center(), init, bad), InputError);
  };
  refused([](FluoroCTRegistrationOptions& b) { b.searchStepMm = 0; });
  refused([](FluoroCTRegistrationOptions& b) { b.searchStarts = 0; });
  refused([](FluoroCTRegistrationOptions& b) { b.searchHalfWidthMm = Vec2(-5, 30); });
  refused([](FluoroCTRegistrationOptions& b) { b.searchHalfWidthMm = Vec2(std::nan(""), 30); });
  refused([](FluoroCTRegistrationOptions& b) { b.searchHalfWidthMm = Vec2(1e6, 1e6); }); // ~1.6e11 grid points
}

} // namespace
} // namespace mtfn

// mtfn bench register: one full registration ("ours") of a 1017^2 simulated fluoroscopy
// image against the paper-sized CT (issue #5 speed goal: <= 1 s median on 2 cores).
//
// What is timed: registerCase from the fixed image in memory to the result pose (C-arm
// pose by PnP, CMA-ES at level 8, BOBYQA at level 4), with the CT and its level volumes
// resident. Generating the CT, simulating the image and preparing the level volumes are
// reported apart. Figures only, never pass/fail; each run uses another CMA-ES seed.
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "DRR/RayCaster.h"
#include "Geometry/ImageLevels.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Registration/CaseRegistration.h"
#include "Registration/Metrics.h"
#include "Similarity/ImageSimilarity.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "Simulation/TargetSampler.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <tuple>

namespace mtfn::cli {
namespace {

struct BenchRegisterOptions {
  std::string ct, method = "ours";
  bool json = false, givenPose = false;
  int runs = 5, threads = 0;
  double initErrorMm = 5, initErrorDeg = 3, primary = 0, secondary = 0;
  FluoroCTRegistrationOptions stages; ///< the knobs a user may turn; defaults as registerCase
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

using Clock = std::chrono::steady_clock;

// ---- Set-up: the CT, one simulated image, its targets, the level volumes ----

struct RegisterBench {
  VolumeF ct;
  CArmSpec carm;   ///< the paper's detector
  CasePoses poses; ///< the truth and the perturbed start
  FrameDefinition frame;
  SimulatedFluoro img;
  std::vector<Vec3> targets; ///< bone targets for the mPD
  CaseRegistrationOptions ro;
  std::unique_ptr<LevelVolumes> volumes;
  double prepareMs = 0; ///< building the level volumes (not in the timed runs)
};

RegisterBench setUpRegisterBench(const BenchRegisterOptions& o) {
  RegisterBench b;
  auto t = Clock::now();
  b.ct = o.ct.empty() ? paperPhantom() : readVolume(o.ct);
  const VolumeF& ct = b.ct;
  log("CT " + std::to_string(ct.size[0]) + "x" + std::to_string(ct.size[1]) + "x" + std::to_string(ct.size[2]) +
      (o.ct.empty() ? " (torso phantom)" : " (" + o.ct + ")") + ": " + std::to_string(msSince(t)) + " ms");

  // The image: the paper's detector, AP unless asked, the init error of the experiments.
  CArmSpec& carm = b.carm;
  carm.width = carm.height = 1017;
  carm.pixelSpacing = Vec2(0.29, 0.29);
  carm.sid = 1000;
  CaseScenario s;
  s.primaryDeg = o.primary;
  s.secondaryDeg = o.secondary;
  s.initErrorMm = o.initErrorMm;
  s.initErrorDeg = o.initErrorDeg;
  carm.sod = s.sod;
  carm.angles = CArmSpec::Angles{s.primaryDeg, s.secondaryDeg};
  const CArmCamera cam = carm.camera();
  b.poses = makeCasePoses(s, ct.center());
  b.frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  t = Clock::now();
  b.img = simulateFluoro(ct, b.frame, cam, b.poses.patientToSource, b.poses.FGToSource);
  log("simulated 1017x1017 fluoroscopy: " + std::to_string(msSince(t)) + " ms");
  b.targets = sampleBoneTargets(ct, cam, b.poses.patientToSource, 20, 300, s.seed);
  if (b.targets.empty()) throw InputError("the CT has no bone targets in view: mPD cannot be measured");

  CaseRegistrationOptions& ro = b.ro;
  ro.method = parseMethod(o.method);
  ro.intensity = o.stages;
  ro.intensity.threads = o.threads;
  if (o.givenPose) ro.givenFGToSource = b.poses.FGToSource;
  if (ro.method == RegistrationMethod::PoseOnly) ro.correctionPatientToFG = b.poses.patientToFG;
  t = Clock::now();
  b.volumes = std::make_unique<LevelVolumes>(prepareLevelVolumes(ct, carm, ro.intensity, o.threads));
  b.prepareMs = msSince(t);
  log("level volumes " + std::to_string(b.volumes->memoryBytes() / 1e6) + " MB: " + std::to_string(b.prepareMs) +
      " ms");
  return b;
}

// ---- Time: one evaluation per level, then the whole registration, run after run ----

/// What one evaluation costs at a stage's level (one thread, at the true pose, no mask):
/// the DRR and the similarity apart, CPU ms.
struct LevelCost {
  int level, radius;
  double drrMs, similarityMs;
};

std::vector<LevelCost> timeOneEvaluation(const RegisterBench& b) {
  std::vector<LevelCost> perLevel;
  const LevelVolumes& volumes = *b.volumes;
  const FluoroCTRegistrationOptions& st = b.ro.intensity;
  for (const auto& [level, radius, weighting] : {std::tuple{st.coarseLevel, st.coarseRadius, st.coarseWeighting},
                                                 std::tuple{st.fineLevel, st.fineRadius, st.fineWeighting}}) {
    PatchGradNccOptions po;
    po.patchRadius = radius;
    po.weighting = weighting;
    po.threads = 1;
    const PatchGradNcc metric(fixedImageAtLevel(b.img.lineIntegral, level), po);
    cv::Mat drr;
    const int n = 20;
    double castCpu = 0, simCpu = 0;
    for (int i = 0; i < n; ++i) {
      double c0 = processCpuMs();
      castDrr(volumes.volume(level), volumes.camera(level), b.poses.patientToSource, volumes.castOptions(level, 1),
              drr);
      castCpu += processCpuMs() - c0;
      c0 = processCpuMs();
      (void)metric.cost(drr);
      simCpu += processCpuMs() - c0;
    }
    perLevel.push_back({level, radius, castCpu / n, simCpu / n});
  }
  return perLevel;
}

/// Per run: wall and CPU ms, each stage's ms and evaluations, the mPD (mm).
struct RegisterRuns {
  std::vector<double> total, cpu, pose, coarse, fine, evals, coarseEvals, fineEvals, mpd;
  std::string status; ///< the last run's
};

/// `runs` registrations with the CMA-ES seeds 1..runs, from the image in memory to the pose.
RegisterRuns timeRegistrations(RegisterBench& b, int runs) {
  RegisterRuns out;
  const CArmCamera cam = b.carm.camera();
  const CaseImage image{b.img.lineIntegral, b.carm, b.frame, b.poses.initPatientToFG};
  std::optional<double> truthCost;
  for (int run = 1; run <= runs; ++run) {
    b.ro.intensity.seed = std::uint64_t(run);
    const auto t = Clock::now();
    const double cpu0 = processCpuMs();
    const CaseRegistrationReport rep = registerCase(image, b.volumes.get(), b.ct.center(), b.ro);
    out.total.push_back(msSince(t));
    out.cpu.push_back(processCpuMs() - cpu0);
    const RegistrationResult& r = rep.result;
    out.status = statusName(r.status);
    out.pose.push_back(1e3 * r.seconds.at("pose"));
    if (rep.intensity) {
      out.coarse.push_back(1e3 * rep.intensity->coarseSeconds);
      out.fine.push_back(1e3 * rep.intensity->fineSeconds);
      out.coarseEvals.push_back(double(rep.intensity->coarseEvaluations));
      out.fineEvals.push_back(double(rep.intensity->fineEvaluations));
      out.evals.push_back(double(rep.intensity->evaluations()));
    }
    out.mpd.push_back(meanProjectionDistance(b.targets, b.poses.patientToSource, *r.PatientToSource, cam));
    if (rep.intensity) {
      // Is the error the optimiser's or the similarity's? The fine-level cost (same mask) at
      // the truth: lower than the result's means the optimiser stopped short of it.
      // The same every run: PnP, and so the mask, do not depend on the CMA-ES seed.
      if (!truthCost) {
        FluoroCTRegistrationOptions at = b.ro.intensity;
        at.mask = rep.intensity->mask;
        truthCost =
            registrationCostAt(b.img.lineIntegral, *b.volumes, b.poses.patientToSource, RegistrationStage::Fine, at);
      }
      log("  fine-level cost: result " + std::to_string(rep.intensity->cost) + ", truth " + std::to_string(*truthCost));
    }
    log("run " + std::to_string(run) + ": " + std::to_string(out.total.back()) + " ms (CPU " +
        std::to_string(out.cpu.back()) + " ms), status " + statusName(r.status) + ", mPD " +
        std::to_string(out.mpd.back()) + " mm" +
        (rep.intensity ? ", " + std::to_string(rep.intensity->evaluations()) + " evaluations" : std::string()));
  }
  return out;
}

// ---- Print: medians and 90th percentiles, as JSON or a table ----

void printRegisterBench(const BenchRegisterOptions& o, const RegisterBench& b, const std::vector<LevelCost>& perLevel,
                        const RegisterRuns& runs) {
  const CArmSpec& carm = b.carm;
  const VolumeF& ct = b.ct;
  const LevelVolumes& volumes = *b.volumes;
  const Stats T = summarise(runs.total), P = summarise(runs.pose), C = summarise(runs.coarse), F = summarise(runs.fine),
              E = summarise(runs.evals), U = summarise(runs.cpu), CE = summarise(runs.coarseEvals),
              FE = summarise(runs.fineEvals), M = summarise(runs.mpd);
  const double coarseMsPerEval = CE.median > 0 ? C.median / CE.median : 0;
  const double fineMsPerEval = FE.median > 0 ? F.median / FE.median : 0;
  if (o.json) {
    nlohmann::json j = {{"name", "register"},
                        {"impl", o.method + (o.givenPose ? " (given C-arm pose)" : "")},
                        {"threads", o.threads},
                        {"median_ms", T.median},
                        {"p90_ms", T.p90},
                        {"cpu_median_ms", U.median},
                        {"peak_rss_mb", peakRssMb()},
                        {"detector", {carm.width, carm.height}},
                        {"ct", {ct.size[0], ct.size[1], ct.size[2]}},
                        {"runs", o.runs},
                        {"status", runs.status},
                        {"evaluations", E.median},
                        {"mPD_mm", M.median},
                        {"mPD_p90_mm", M.p90},
                        {"pose_ms", P.median},
                        {"coarse_ms", C.median},
                        {"coarse_evaluations", CE.median},
                        {"coarse_ms_per_evaluation", coarseMsPerEval},
                        {"fine_ms", F.median},
                        {"fine_evaluations", FE.median},
                        {"fine_ms_per_evaluation", fineMsPerEval},
                        {"prepare_ms", b.prepareMs},
                        {"level_volumes_mb", volumes.memoryBytes() / 1e6}};
    for (const LevelCost& l : perLevel)
      j["level" + std::to_string(l.level) + "_cpu_ms"] = {{"drr", l.drrMs}, {"similarity", l.similarityMs}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("register (%s%s), %dx%d image, CT %dx%dx%d, threads %d, %d runs (data resident)\n", o.method.c_str(),
              o.givenPose ? ", given C-arm pose" : "", carm.width, carm.height, ct.size[0], ct.size[1], ct.size[2],
              o.threads, o.runs);
  std::printf("  total     median %8.1f ms  p90 %8.1f ms   status %s\n", T.median, T.p90, runs.status.c_str());
  std::printf("  CPU       median %8.1f ms (all threads; the wall clock on an idle machine is about this / threads)\n",
              U.median);
  std::printf("  pose      median %8.1f ms\n", P.median);
  std::printf("  coarse    median %8.1f ms  %6.0f evaluations  %.2f ms/evaluation (level %d)\n", C.median, CE.median,
              coarseMsPerEval, b.ro.intensity.coarseLevel);
  std::printf("  fine      median %8.1f ms  %6.0f evaluations  %.2f ms/evaluation (level %d)\n", F.median, FE.median,
              fineMsPerEval, b.ro.intensity.fineLevel);
  for (const LevelCost& l : perLevel)
    std::printf("  level %d   one evaluation, 1 thread: DRR %.2f ms + PGNCC (r = %d) %.2f ms CPU\n", l.level, l.drrMs,
                l.radius, l.similarityMs);
  std::printf("  mPD       median %8.3f mm  p90 %.3f mm\n", M.median, M.p90);
  std::printf("  prepare   %8.1f ms (level volumes, %.0f MB, not in the total)\n", b.prepareMs,
              volumes.memoryBytes() / 1e6);
  std::printf("  peak RSS  %8.0f MB\n", peakRssMb());
}

void runBenchRegister(const BenchRegisterOptions& o) {
  if (o.runs < 1) throw InputError("--runs must be >= 1");
  RegisterBench b = setUpRegisterBench(o);
  const std::vector<LevelCost> perLevel = timeOneEvaluation(b);
  const RegisterRuns runs = timeRegistrations(b, o.runs);
  printRegisterBench(o, b, perLevel, runs);
}

void addBenchRegister(CLI::App& bench) {
  auto o = std::make_shared<BenchRegisterOptions>();
  auto* sub = bench.add_subcommand(
      "register",
      "One full registration of a simulated 1017^2 image against the paper-sized CT (timed from the "
      "image in memory to the pose; CT and level volumes resident)");
  sub->add_option("--ct", o->ct, "CT to use (default: the torso phantom on a 365x280x797, 0.8x0.8x0.5 mm grid)")
      ->check(CLI::ExistingPath);
  sub->add_option("--method", o->method, "ours | naive | pose-only")
      ->capture_default_str()
      ->check(CLI::IsMember({"ours", "naive", "pose-only"}));
  sub->add_option("--runs", o->runs, "Registrations (CMA-ES seeds 1..runs)")->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
  sub->add_option("--init-error-mm", o->initErrorMm, "Translation error of the initial patient pose, mm")
      ->capture_default_str();
  sub->add_option("--init-error-deg", o->initErrorDeg, "Rotation error of the initial patient pose, deg")
      ->capture_default_str();
  sub->add_option("--primary", o->primary, "C-arm primary angle, deg (LAO > 0)")->capture_default_str();
  sub->add_option("--secondary", o->secondary, "C-arm secondary angle, deg (CRA > 0)")->capture_default_str();
  sub->add_option("--population", o->stages.populationSize, "CMA-ES population")->capture_default_str();
  sub->add_option("--coarse-tolx", o->stages.coarseTolX, "CMA-ES tolX, in initial sigmas")->capture_default_str();
  sub->add_option("--coarse-max-evaluations", o->stages.coarseMaxEvaluations, "CMA-ES budget")->capture_default_str();
  sub->add_option("--fine-xtol", o->stages.fineXtolRel, "BOBYQA final trust radius, relative to its initial step")
      ->capture_default_str();
  sub->add_option("--fine-max-evaluations", o->stages.fineMaxEvaluations, "BOBYQA budget")->capture_default_str();
  sub->add_option("--coarse-volume-ratio", o->stages.coarseVolumeRatio,
                  "Coarse level's CT voxel side / pixel footprint")
      ->capture_default_str();
  sub->add_option("--fine-volume-ratio", o->stages.fineVolumeRatio,
                  "Fine level's CT voxel side / pixel footprint (larger: coarser, faster DRRs)")
      ->capture_default_str();
  sub->add_option_function<std::string>(
         "--weighting",
         [o](const std::string& w) { o->stages.coarseWeighting = o->stages.fineWeighting = parsePatchWeighting(w); },
         "PGNCC patch weighting of both stages: signal (default) | uniform (xreg's)")
      ->check(CLI::IsMember(patchWeightingNames()));
  sub->add_flag("--given-carm-pose", o->givenPose,
                "Use the true C-arm pose instead of PnP (times the intensity step alone)");
  sub->add_flag("--json", o->json, "One JSON object on stdout (Docs/Formats.md); logs on stderr");
  sub->callback([o] { runBenchRegister(*o); });
}

const SubcommandRegistration reg{"bench", "register", &addBenchRegister};
} // namespace
} // namespace mtfn::cli

// mtfn bench pose: detect + match + DLT + PnP on one 1017^2 frame in memory (issue 11 goals:
// <= 10 ms with a prior, <= 20 ms without, on 2 cores), on the default simulator's image or
// under a strong FG coil pattern (the varied simulator, Simulation/ImagingVariations.h), with
// and without the torso behind the frame. Figures only, never pass/fail (Docs/Experiments-Pose.md).
//
// Timed per run: estimateCArmPose without a prior, with a prior (the truth moved by 2 deg
// and (3, -2, 5) mm: the previous frame in live navigation), and detectFiducials alone over
// the whole image (the prior-free expected sizes). Rendering is not timed.
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "IO/CaseIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/ImagingVariations.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

namespace mtfn::cli {
namespace {

struct BenchPoseOptions {
  int runs = 20, threads = 0;
  std::string coils = "none";
  bool anatomy = false, json = false;
};

void runBenchPose(const BenchPoseOptions& o) {
  using Clock = std::chrono::steady_clock;
  if (o.runs < 1) throw InputError("--runs must be >= 1");
  VolumeF patient({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f);
  if (o.anatomy) {
    PhantomGrid g;
    g.size = {183, 140, 200};
    g.spacing = Vec3(1.6, 1.6, 2.0);
    patient = generateTorsoPhantom(g);
  }
  ImagingVariations var;
  if (o.coils != "none") {
    CoilPattern p; // the strongest of the study's range, dense
    p.traceWidthMm = 1.5;
    p.lineIntegral = 0.1;
    p.planeZ = -8;
    p.pitch = 8;
    p.innerHalfSize = 6;
    p.turns = 6;
    p.rotationDeg = 17;
    if (o.coils == "loops") p.family = CoilPattern::Family::RectangularLoops;
    else if (o.coils == "grid") p.family = CoilPattern::Family::Grid;
    else if (o.coils == "spiral") p.family = CoilPattern::Family::Spiral;
    else throw InputError("--coils must be none, loops, grid or spiral");
    var.coils = p;
  }
  const CArmCamera cam(1017, 1017, 1000, Vec2(0.29, 0.29));
  CaseScenario s;
  s.primaryDeg = 10;
  s.secondaryDeg = 1;
  const CasePoses poses = makeCasePoses(s, patient.center());
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  SimulationOptions so;
  so.seed = 1;
  const cv::Mat L =
      simulateVariedFluoro(patient, frame, cam, poses.patientToSource, poses.FGToSource, so, var).lineIntegral;
  const int threads = o.threads > 0 ? o.threads : defaultThreadCount();
  CArmPoseOptions free;
  free.threads = o.threads;
  CArmPoseOptions prior = free;
  prior.priorFGToSource =
      poses.FGToSource * makeRigid(Eigen::AngleAxisd(2 * M_PI / 180, Vec3::UnitX()).toRotationMatrix(), Vec3(3, -2, 5));
  const double f = cam.focalLengthPx().x();
  FiducialDetectionOptions det;
  det.minDiameterPx = 4.0 * f / free.maxDepth;
  det.maxDiameterPx = 4.0 * f / free.minDepth;
  det.threads = o.threads;
  std::vector<double> wallFree, wallPrior, cpuFree, cpuPrior, detect;
  size_t matchedFree = 0, matchedPrior = 0, blobs = 0;
  std::string refusal;
  auto ms = [](Clock::time_point a, Clock::time_point b) { return 1e3 * std::chrono::duration<double>(b - a).count(); };
  for (int run = -1; run < o.runs; ++run) { // run -1: warm-up
    double c0 = processCpuMs();
    auto t0 = Clock::now();
    const CArmPoseEstimate a = tryEstimateCArmPose(L, cam, frame, free);
    auto t1 = Clock::now();
    double c1 = processCpuMs();
    const CArmPoseEstimate b = tryEstimateCArmPose(L, cam, frame, prior);
    auto t2 = Clock::now();
    double c2 = processCpuMs();
    const std::vector<FiducialDetection> d = detectFiducials(L, det);
    auto t3 = Clock::now();
    if (run < 0) continue;
    wallFree.push_back(ms(t0, t1));
    wallPrior.push_back(ms(t1, t2));
    detect.push_back(ms(t2, t3));
    cpuFree.push_back(c1 - c0);
    cpuPrior.push_back(c2 - c1);
    matchedFree = a.fiducialIds.size();
    matchedPrior = b.fiducialIds.size();
    blobs = d.size();
    refusal = a.refusal.empty() ? b.refusal : a.refusal;
  }
  const Stats wf = summarise(wallFree), wp = summarise(wallPrior), cf = summarise(cpuFree), cp = summarise(cpuPrior),
              dt = summarise(detect);
  if (o.json) {
    nlohmann::json j = {{"name", "pose"},
                        {"threads", threads},
                        {"coils", o.coils},
                        {"anatomy", o.anatomy},
                        {"detector", {1017, 1017}},
                        {"median_ms", wf.median},
                        {"p90_ms", wf.p90},
                        {"cpu_median_ms", cf.median},
                        {"prior_median_ms", wp.median},
                        {"prior_p90_ms", wp.p90},
                        {"prior_cpu_median_ms", cp.median},
                        {"detect_median_ms", dt.median},
                        {"matched_without_prior", matchedFree},
                        {"matched_with_prior", matchedPrior},
                        {"blobs", blobs},
                        {"peak_rss_mb", peakRssMb()},
                        {"runs", o.runs}};
    if (!refusal.empty()) j["refusal"] = refusal;
    std::cout << j.dump() << "\n";
  } else {
    std::printf("bench pose (1017x1017, LAO10/CRA1, coils %s, %s, %d threads, %d runs):\n", o.coils.c_str(),
                o.anatomy ? "torso behind the frame" : "frame only", threads, o.runs);
    std::printf("  without prior: wall median %.2f ms (p90 %.2f), CPU %.2f ms; %zu of 19 matched\n", wf.median, wf.p90,
                cf.median, matchedFree);
    std::printf("  with prior:    wall median %.2f ms (p90 %.2f), CPU %.2f ms; %zu of 19 matched\n", wp.median, wp.p90,
                cp.median, matchedPrior);
    std::printf("  detection alone (whole image): median %.2f ms, %zu blobs\n", dt.median, blobs);
    if (!refusal.empty()) std::printf("  refused: %s\n", refusal.c_str());
  }
}

void addBenchPose(CLI::App& bench) {
  auto o = std::make_shared<BenchPoseOptions>();
  auto* sub = bench.add_subcommand("pose", "Detect + match + DLT + PnP on a 1017^2 frame, with and without a prior");
  sub->add_option("--runs", o->runs, "Timed runs")->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
  sub->add_option(
         "--coils", o->coils,
         "FG coil pattern: none (the frame's own loops), loops, grid, spiral (the strongest traces of the study's range)")
      ->capture_default_str();
  sub->add_flag("--with-anatomy", o->anatomy, "The torso phantom behind the frame");
  sub->add_flag("--json", o->json, "One JSON line on stdout");
  sub->callback([o] { runBenchPose(*o); });
}

const SubcommandRegistration reg{"bench", "pose", &addBenchPose};
} // namespace
} // namespace mtfn::cli

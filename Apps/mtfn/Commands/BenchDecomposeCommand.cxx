// mtfn bench decompose: crop + decomposition + detection of a 1017^2 fluoroscopy image
// grabbed from a 1280x1024 monitor (issue 12 goal: <= 30 ms; the paper's network: 70 ms on
// a GPU). Figures only, never pass/fail (Docs/Architecture.md "Quality bar").
//
// What is timed, per run, with the frame in memory: findFluoroRegion + croppedFluoro + the
// display-to-line-integral map (crop), decomposeFluoro seeded by its own detection
// (decompose), detectFiducials on the residual (detect). Simulating the image and the
// sphere profile's one-time table are not timed (a warm-up run builds the table).
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Core/StepTimer.h"
#include "Decomposition/FluoroDecomposition.h"
#include "IO/CaseIO.h"
#include "Monitor/MonitorCrop.h"
#include "Phantom/PhantomGenerator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"

#include <nlohmann/json.hpp>

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>

namespace mtfn::cli {
namespace {

struct BenchDecomposeOptions {
  int runs = 20, threads = 0;
  double primary = 0, secondary = 0;
  bool json = false, reuseMemory = true;
};

void runBenchDecompose(const BenchDecomposeOptions& o) {
  using Clock = std::chrono::steady_clock;
  if (o.runs < 1) throw InputError("--runs must be >= 1");
  PhantomGrid g;
  g.size = {92, 70, 100};
  g.spacing = Vec3(3.2, 3.2, 4);
  g.supersampling = 2;
  const VolumeF ct = generateTorsoPhantom(g);
  const CArmCamera cam(1017, 1017, 1000, Vec2(0.29, 0.29));
  CaseScenario s;
  s.primaryDeg = o.primary;
  s.secondaryDeg = o.secondary;
  const CasePoses poses = makeCasePoses(s, ct.center());
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const SimulatedFluoro img = simulateFluoro(ct, frame, cam, poses.patientToSource, poses.FGToSource);
  // The monitor: the line integrals windowed linearly into grey 30..230 (attenuation dark,
  // as a monitor's window shows them) on a black 1280x1024 frame, as a frame grabber
  // delivers it; the crop maps the grey back through the same window.
  double lmin, lmax;
  cv::minMaxLoc(img.lineIntegral, &lmin, &lmax);
  const double span = std::max(lmax - lmin, 1e-6);
  cv::Mat display;
  img.lineIntegral.convertTo(display, CV_8U, -200.0 / span, 230.0 + 200.0 * lmin / span);
  cv::Mat monitor(1024, 1280, CV_8UC3, cv::Scalar(0, 0, 0)), bgr;
  cv::cvtColor(display, bgr, cv::COLOR_GRAY2BGR);
  const cv::Rect where(131, 3, 1017, 1017);
  bgr.copyTo(monitor(where));
  DecompositionOptions dopt = decompositionOptionsFor(cam, frame);
  dopt.threads = o.threads;
  dopt.detection.threads = o.threads;
  const int threads = o.threads > 0 ? o.threads : defaultThreadCount();
  // OpenCV's own loops on as many threads as ours (its pool otherwise takes every core).
  cv::setNumThreads(threads);
  if (o.reuseMemory) keepFreedBuffersForReuse(); // as a long-running navigation process does

  // Per step, in order of first appearance: wall and CPU ms of each run.
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> wall, cpuMs;
  std::vector<double> total, cpu;
  size_t fiducials = 0, traces = 0, detected = 0;
  for (int run = -1; run < o.runs; ++run) { // run -1: warm-up (the profile table)
    std::vector<StepTime> steps;
    const double c0 = processCpuMs();
    const auto t0 = Clock::now();
    StepTimer timer;
    const MonitorCrop mc = findFluoroRegion(monitor);
    if (!mc.found) throw ProcessingError("bench decompose: the fluoroscopic region was not found");
    const cv::Mat grey = croppedFluoro(monitor, mc);
    cv::Mat L;
    grey.convertTo(L, CV_32F, -span / 200.0, lmin + 230.0 * span / 200.0);
    timer.mark(steps, "crop");
    const FluoroDecomposition d = decomposeFluoro(L, dopt);
    timer.restart();
    FiducialDetectionOptions detOpt = dopt.detection;
    const std::vector<FiducialDetection> found = detectFiducials(L, detOpt, d.residual);
    std::vector<StepTime> detStep;
    timer.mark(detStep, "detect on residual");
    const auto t3 = Clock::now();
    const double c1 = processCpuMs();
    if (run < 0) continue;
    for (const StepTime& st : d.timing) steps.push_back({"decomposition: " + st.step, st.wallMs, st.cpuMs});
    steps.insert(steps.end(), detStep.begin(), detStep.end());
    for (const StepTime& st : steps) {
      if (!wall.count(st.step)) order.push_back(st.step);
      wall[st.step].push_back(st.wallMs);
      cpuMs[st.step].push_back(st.cpuMs);
    }
    total.push_back(1e3 * std::chrono::duration<double>(t3 - t0).count());
    cpu.push_back(c1 - c0);
    fiducials = d.fiducials.size();
    traces = d.coilTraces.size();
    detected = found.size();
  }
  const Stats sa = summarise(total), su = summarise(cpu);
  if (o.json) {
    nlohmann::json steps = nlohmann::json::object();
    for (const std::string& k : order)
      steps[k] = {{"wall_median_ms", summarise(wall[k]).median}, {"cpu_median_ms", summarise(cpuMs[k]).median}};
    nlohmann::json j = {{"name", "decompose"},
                        {"impl", "classical"},
                        {"threads", threads},
                        {"reuse_memory", o.reuseMemory},
                        {"median_ms", sa.median},
                        {"p90_ms", sa.p90},
                        {"peak_rss_mb", peakRssMb()},
                        {"detector", {1017, 1017}},
                        {"monitor", {1280, 1024}},
                        {"steps", steps},
                        {"cpu_median_ms", su.median},
                        {"fiducials", fiducials},
                        {"coil_traces", traces},
                        {"detected_on_residual", detected},
                        {"runs", o.runs}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("bench decompose (1017x1017 in a 1280x1024 monitor frame, %d threads, %d runs, medians%s):\n", threads,
                o.runs, o.reuseMemory ? "" : ", no memory reuse");
    for (const std::string& k : order)
      std::printf("  %-32s wall %7.1f ms  CPU %7.1f ms\n", k.c_str(), summarise(wall[k]).median,
                  summarise(cpuMs[k]).median);
    std::printf(
        "  total %.1f ms (p90 %.1f), CPU %.1f ms; %zu fiducials, %zu coil stretches, %zu blobs on the residual\n",
        sa.median, sa.p90, su.median, fiducials, traces, detected);
  }
}

void addBenchDecompose(CLI::App& bench) {
  auto o = std::make_shared<BenchDecomposeOptions>();
  auto* sub = bench.add_subcommand("decompose", "Crop + decomposition + detection of a 1017^2 frame (figures only)");
  sub->add_option("--runs", o->runs, "Timed runs")->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
  sub->add_option("--primary", o->primary, "LAO/RAO angle of the view (deg)")->capture_default_str();
  sub->add_option("--secondary", o->secondary, "CRA/CAU angle of the view (deg)")->capture_default_str();
  sub->add_flag("--json", o->json, "One JSON line on stdout");
  sub->add_flag("!--no-reuse-memory", o->reuseMemory,
                "Let glibc map and fault in every large buffer afresh (its default) instead of keeping freed ones");
  sub->callback([o] { runBenchDecompose(*o); });
}

const SubcommandRegistration reg{"bench", "decompose", &addBenchDecompose};
} // namespace
} // namespace mtfn::cli

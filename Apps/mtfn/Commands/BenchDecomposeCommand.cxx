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

namespace mtfn::cli {
namespace {

struct BenchDecomposeOptions {
  int runs = 20, threads = 0;
  double primary = 0, secondary = 0;
  bool json = false;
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

  std::vector<double> crop, dec, det, total, cpu;
  size_t fiducials = 0, traces = 0, detected = 0;
  for (int run = -1; run < o.runs; ++run) { // run -1: warm-up (the profile table)
    const double c0 = processCpuMs();
    const auto t0 = Clock::now();
    const MonitorCrop mc = findFluoroRegion(monitor);
    if (!mc.found) throw ProcessingError("bench decompose: the fluoroscopic region was not found");
    const cv::Mat grey = croppedFluoro(monitor, mc);
    cv::Mat L;
    grey.convertTo(L, CV_32F, -span / 200.0, lmin + 230.0 * span / 200.0);
    const auto t1 = Clock::now();
    const FluoroDecomposition d = decomposeFluoro(L, dopt);
    const auto t2 = Clock::now();
    FiducialDetectionOptions detOpt = dopt.detection;
    const std::vector<FiducialDetection> found = detectFiducials(L, detOpt, d.residual);
    const auto t3 = Clock::now();
    const double c1 = processCpuMs();
    if (run < 0) continue;
    auto ms = [](Clock::time_point a, Clock::time_point b) {
      return 1e3 * std::chrono::duration<double>(b - a).count();
    };
    crop.push_back(ms(t0, t1));
    dec.push_back(ms(t1, t2));
    det.push_back(ms(t2, t3));
    total.push_back(ms(t0, t3));
    cpu.push_back(c1 - c0);
    fiducials = d.fiducials.size();
    traces = d.coilTraces.size();
    detected = found.size();
  }
  const Stats sc = summarise(crop), sd = summarise(dec), st = summarise(det), sa = summarise(total),
              su = summarise(cpu);
  if (o.json) {
    nlohmann::json j = {{"name", "decompose"},
                        {"impl", "classical"},
                        {"threads", threads},
                        {"median_ms", sa.median},
                        {"p90_ms", sa.p90},
                        {"peak_rss_mb", peakRssMb()},
                        {"detector", {1017, 1017}},
                        {"monitor", {1280, 1024}},
                        {"crop_median_ms", sc.median},
                        {"decompose_median_ms", sd.median},
                        {"detect_median_ms", st.median},
                        {"cpu_median_ms", su.median},
                        {"fiducials", fiducials},
                        {"coil_traces", traces},
                        {"detected_on_residual", detected},
                        {"runs", o.runs}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("bench decompose (1017x1017 in a 1280x1024 monitor frame, %d threads, %d runs, medians):\n", threads,
                o.runs);
    std::printf("  crop %.1f ms, decomposition %.1f ms, detection on the residual %.1f ms\n", sc.median, sd.median,
                st.median);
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
  sub->callback([o] { runBenchDecompose(*o); });
}

const SubcommandRegistration reg{"bench", "decompose", &addBenchDecompose};
} // namespace
} // namespace mtfn::cli

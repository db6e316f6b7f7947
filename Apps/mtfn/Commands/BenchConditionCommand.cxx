// mtfn bench condition: the whole conditioning chain (Conditioning/MonitorConditioning.h) on
// a simulated 1920x1080 monitor frame showing a 1017^2 fluoroscopy with its SID and angles:
// crop, OCR, line integrals, the pose on the raw crop, the decomposition seeded by it, the
// fiducials on the residual; wall and CPU per step (issue 12 goal: crop + decomposition +
// detection <= 30 ms). Figures only, never pass/fail (Docs/Architecture.md "Quality bar").
//
// One long-lived overlay reader, as the live session holds it: after the warm-up run the
// text regions are unchanged and the OCR only compares them (mtfn bench ocr times a read).
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Conditioning/MonitorConditioning.h"
#include "Core/Error.h"
#include "Core/Parallel.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>

#include <cstdio>
#include <iostream>
#include <map>

namespace mtfn::cli {
namespace {

struct BenchConditionOptions {
  int runs = 10, threads = 0;
  bool json = false, reuseMemory = true;
};

void runBenchCondition(const BenchConditionOptions& o) {
  if (o.runs < 1) throw InputError("--runs must be >= 1");
  const int threads = o.threads > 0 ? o.threads : defaultThreadCount();
  cv::setNumThreads(threads);
  if (o.reuseMemory) keepFreedBuffersForReuse(); // as a long-running navigation process does
  PhantomGrid g;
  g.size = {92, 70, 100};
  g.spacing = Vec3(3.2, 3.2, 4);
  g.supersampling = 2;
  const VolumeF ct = generateTorsoPhantom(g);
  const CArmCamera cam(1017, 1017, 1000, Vec2(0.29, 0.29));
  const CasePoses poses = makeCasePoses(CaseScenario{}, ct.center());
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const SimulatedFluoro img = simulateFluoro(ct, frame, cam, poses.patientToSource, poses.FGToSource);
  // The monitor's window: line integrals 0..6 to grey 230..30 (attenuation dark), I0 230.
  cv::Mat grey;
  img.lineIntegral.convertTo(grey, CV_8U, -200.0 / 6.0, 230.0);
  const MonitorLayout layout = readMonitorLayout(monitorLayoutPath("simulated"));
  MonitorFrameSpec spec;
  spec.width = 1920;
  spec.height = 1080;
  spec.fluoroRect = cv::Rect(40, 31, 1017, 1017);
  spec.texts = {{"sid", sidOverlayText(1000, true)},
                {"primary", primaryOverlayText(0)},
                {"secondary", secondaryOverlayText(0, false)}};
  const cv::Mat monitor = simulateMonitorFrame(grey, layout, spec).bgr;
  CArmSpec carm;
  carm.width = 1017;
  carm.height = 1017;
  carm.pixelSpacing = Vec2(0.29, 0.29);
  carm.sid = 900; // stale: the OCR reads 1000
  carm.intensity = CArmSpec::Intensity::Display;
  carm.i0 = 230;
  OverlayReader reader;
  ConditioningOptions co;
  co.threads = threads;

  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> wall, cpu;
  std::vector<double> total, totalCpu;
  ConditionedFrame last;
  for (int run = -1; run < o.runs; ++run) { // run -1: warm-up (Tesseract's first read, the profile table)
    last = conditionMonitorFrame(monitor, layout, carm, frame, reader, co);
    if (run < 0) continue;
    double w = 0, c = 0;
    for (const StepTime& st : last.timing) {
      if (!wall.count(st.step)) order.push_back(st.step);
      wall[st.step].push_back(st.wallMs);
      cpu[st.step].push_back(st.cpuMs);
      w += st.wallMs;
      c += st.cpuMs;
    }
    for (const StepTime& st : last.decomposition.timing) { // its parts, apart
      const std::string k = "decomposition: " + st.step;
      if (!wall.count(k)) order.push_back(k);
      wall[k].push_back(st.wallMs);
      cpu[k].push_back(st.cpuMs);
    }
    total.push_back(w);
    totalCpu.push_back(c);
  }
  const Stats sw = summarise(total), sc = summarise(totalCpu);
  const size_t matched = last.pose ? last.pose->fiducialIds.size() : 0;
  if (o.json) {
    nlohmann::json steps = nlohmann::json::object();
    for (const std::string& k : order)
      steps[k] = {{"wall_median_ms", summarise(wall[k]).median}, {"cpu_median_ms", summarise(cpu[k]).median}};
    nlohmann::json j = {{"name", "condition"},
                        {"threads", threads},
                        {"reuse_memory", o.reuseMemory},
                        {"median_ms", sw.median},
                        {"p90_ms", sw.p90},
                        {"cpu_median_ms", sc.median},
                        {"peak_rss_mb", peakRssMb()},
                        {"monitor", {1920, 1080}},
                        {"detector", {1017, 1017}},
                        {"steps", steps},
                        {"sid_mm", last.input.reading.sidMm ? *last.input.reading.sidMm : 0.0},
                        {"fiducials_matched", matched},
                        {"fiducials_on_residual", last.fiducials.size()},
                        {"coil_traces", last.decomposition.coilTraces.size()},
                        {"runs", o.runs}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("bench condition (1017x1017 in a 1920x1080 monitor frame, %d threads, %d runs, medians%s):\n", threads,
                o.runs, o.reuseMemory ? "" : ", no memory reuse");
    for (const std::string& k : order)
      std::printf("  %-22s wall %7.1f ms  CPU %7.1f ms\n",
                  (k.rfind("decomposition: ", 0) == 0 ? "  " + k.substr(15) : k).c_str(), summarise(wall[k]).median,
                  summarise(cpu[k]).median);
    std::printf(
        "  total %.1f ms (p90 %.1f), CPU %.1f ms; SID %.0f mm, %zu fiducials matched, %zu on the residual, "
        "%zu coil stretches\n",
        sw.median, sw.p90, sc.median, last.input.reading.sidMm ? *last.input.reading.sidMm : 0.0, matched,
        last.fiducials.size(), last.decomposition.coilTraces.size());
  }
}

void addBenchCondition(CLI::App& bench) {
  auto o = std::make_shared<BenchConditionOptions>();
  auto* sub = bench.add_subcommand(
      "condition", "The conditioning chain on a simulated monitor frame: wall and CPU per step (figures only)");
  sub->add_option("--runs", o->runs, "Timed runs")->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
  sub->add_flag("--json", o->json, "One JSON line on stdout");
  sub->add_flag("!--no-reuse-memory", o->reuseMemory,
                "Let glibc map and fault in every large buffer afresh (its default) instead of keeping freed ones");
  sub->callback([o] { runBenchCondition(*o); });
}

const SubcommandRegistration reg{"bench", "condition", &addBenchCondition};
} // namespace
} // namespace mtfn::cli

// mtfn experiment monitor-ocr: the overlay OCR on simulated monitor frames across fonts, sizes,
// themes and degradations, recall per text-size band and wrong-but-valid counts; and
// mtfn bench ocr: the time of one OCR read of a changed region and of an unchanged one
// (Docs/Monitor.md). Figures only; the safety goal (no wrong value valid) sets exit code 4.
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Evaluation/MonitorOcrStudy.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/OverlayReader.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>

namespace mtfn::cli {
namespace {

struct MonitorOcrOptions {
  bool full = false, json = false, failures = false;
  std::uint64_t seed = 7;
  int every = 1; ///< every n-th case only (a sample of the sweep on a busy machine)
  std::string tessdata;
};

std::string fontName(const std::string& path) { return path.substr(path.rfind('/') + 1); }

MonitorLayout simulatedLayout() { return readMonitorLayout(monitorLayoutPath("simulated")); }

void runMonitorOcrExperiment(const MonitorOcrOptions& o) {
  OverlayReaderOptions ro;
  ro.tessdataDir = o.tessdata;
  OverlayReader reader(ro);
  const MonitorLayout layout = simulatedLayout();
  const cv::Mat picture = syntheticFluoroPicture({700, 700}, 11);
  std::vector<MonitorOcrCase> cases;
  const std::vector<MonitorOcrCase> all = monitorOcrCases(o.full, o.seed);
  for (size_t i = 0; i < all.size(); i += static_cast<size_t>(o.every)) cases.push_back(all[i]);
  log("monitor-ocr: " + std::to_string(cases.size()) + " frames (" + (o.full ? "full sweep" : "small set") + ")");
  std::vector<MonitorOcrOutcome> outcomes;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < cases.size(); ++i) {
    outcomes.push_back(runMonitorOcrCase(reader, layout, picture, cases[i]));
    const MonitorOcrOutcome& r = outcomes.back();
    if (o.failures && r.correct != 3) {
      std::string line = "#" + std::to_string(i) + " " + fontName(r.c.font) + " " + std::to_string(r.c.textPx) +
                         " px x" + std::to_string(r.c.scale).substr(0, 4) + " blur " +
                         std::to_string(r.c.blurSigma).substr(0, 3) + " jpeg " + std::to_string(r.c.jpegQuality) +
                         " noise " + std::to_string(r.c.noiseSigma).substr(0, 3) + (r.c.darkTheme ? " dark" : " light");
      for (size_t k = 0; k < r.texts.size(); ++k)
        if (r.verdicts[k] != "right") line += " | \"" + r.texts[k] + "\" " + r.verdicts[k];
      log(line);
    }
    if ((i + 1) % 100 == 0) log(std::to_string(i + 1) + " of " + std::to_string(cases.size()) + " frames");
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<double> readMs;
  for (const MonitorOcrOutcome& r : outcomes) readMs.push_back(r.readMs);
  const Stats t = summarise(readMs);
  const std::vector<MonitorOcrSummary> bands = summarizeMonitorOcr(outcomes);
  int wrong = 0;
  for (const MonitorOcrSummary& s : bands) wrong += s.wrongValid;
  if (o.json) {
    nlohmann::json j = {{"name", "monitor-ocr"},
                        {"set", o.full ? "full" : "small"},
                        {"seed", o.seed},
                        {"every", o.every},
                        {"frames", cases.size()},
                        {"seconds", seconds},
                        {"read_median_ms", t.median},
                        {"read_p90_ms", t.p90}};
    for (const MonitorOcrSummary& s : bands)
      j["bands"].push_back({{"text_px", s.sizeClass},
                            {"frames", s.frames},
                            {"fields", s.fields},
                            {"right", s.correct},
                            {"flagged", s.flagged},
                            {"wrong_valid", s.wrongValid},
                            {"recall", s.correctFraction()}});
    std::cout << j.dump() << "\n";
  } else {
    std::printf("monitor OCR, %s (%zu frames%s, seed %llu): SID, primary and secondary per frame\n",
                o.full ? "full sweep" : "small set", cases.size(),
                o.every > 1 ? (", every " + std::to_string(o.every) + "th").c_str() : "",
                static_cast<unsigned long long>(o.seed));
    std::printf("  %-9s %7s %7s %7s %8s %12s %8s\n", "text", "frames", "fields", "right", "flagged", "wrong-valid",
                "recall");
    for (const MonitorOcrSummary& s : bands)
      if (s.frames)
        std::printf("  %-9s %7d %7d %7d %8d %12d %7.1f%%\n", s.sizeClass.c_str(), s.frames, s.fields, s.correct,
                    s.flagged, s.wrongValid, 100 * s.correctFraction());
    std::printf("  read of a frame's fields (first read, Tesseract ran): median %.1f ms, p90 %.1f ms; %.0f s in all\n",
                t.median, t.p90, seconds);
    std::printf("  goals: recall >= 99 %% at >= 14 px, >= 95 %% at 10-13 px; wrong-valid 0\n");
  }
  if (wrong > 0) setExitCode(Flagged);
}

void addMonitorOcrExperiment(CLI::App& parent) {
  auto o = std::make_shared<MonitorOcrOptions>();
  auto* sub = parent.add_subcommand(
      "monitor-ocr", "Overlay OCR (SID, angles) on simulated monitor frames: recall per text size, wrong-valid counts");
  sub->add_flag("--full", o->full,
                "The full sweep (8 fonts x 12 sizes x 2 themes x 4 degradations) instead of the "
                "small set the tests use");
  sub->add_option("--seed", o->seed, "Seed of the shown values and degradations")->capture_default_str();
  sub->add_flag("--failures", o->failures, "Log every frame with a field not read right");
  sub->add_option("--every", o->every, "Every n-th frame of the set only (a sample)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--tessdata", o->tessdata, "Tesseract's tessdata folder (default $TESSDATA_PREFIX, else Debian's)");
  sub->add_flag("--json", o->json, "One JSON object on stdout; logs on stderr");
  sub->callback([o] { runMonitorOcrExperiment(*o); });
}

struct BenchOcrOptions {
  int runs = 40, textPx = 20;
  bool json = false;
  std::string tessdata;
};

void runBenchOcr(const BenchOcrOptions& o) {
  OverlayReaderOptions ro;
  ro.tessdataDir = o.tessdata;
  OverlayReader reader(ro);
  const MonitorLayout layout = simulatedLayout();
  const cv::Mat picture = syntheticFluoroPicture({700, 700}, 11);
  // Frames rendered beforehand (resident); each differs from the one before in every
  // geometry field, so each read of the sequence is of changed regions.
  std::vector<cv::Mat> frames;
  for (int i = 0; i < o.runs; ++i) {
    MonitorFrameSpec s;
    s.textPx = o.textPx;
    s.seed = static_cast<std::uint64_t>(i + 1);
    s.texts = {{"sid", sidOverlayText(900 + 10 * (i % 30), true)},
               {"primary", primaryOverlayText(-60 + 3 * i % 120)},
               {"secondary", secondaryOverlayText(-30 + (7 * i) % 60 + 1, i % 2 == 1)}};
    frames.push_back(simulateMonitorFrame(picture, layout, s).bgr);
  }
  reader.read(frames.back(), layout); // warm-up: Tesseract's first recognition allocates
  std::vector<double> changed, perField, unchanged, renderings, cpuPerField, cpuUnchanged;
  int geometryFields = 0;
  for (const MonitorField& f : layout.fields) geometryFields += f.kind != MonitorFieldKind::Extra ? 1 : 0;
  for (const cv::Mat& frame : frames) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = processCpuMs();
    const MonitorReading r = reader.read(frame, layout);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = processCpuMs() - c0;
    int changedFields = 0, rendered = 0;
    for (const FieldReading& f : r.fields)
      if (f.reread && f.kind != MonitorFieldKind::Extra && !f.rawText.empty()) {
        ++changedFields;
        rendered += f.renderingsRead;
      }
    changed.push_back(ms);
    if (changedFields) {
      perField.push_back(ms / changedFields);
      cpuPerField.push_back(cpu / changedFields);
      renderings.push_back(double(rendered) / changedFields);
    }
    // The same frame again: every region unchanged, so no recognition at all.
    t0 = std::chrono::steady_clock::now();
    c0 = processCpuMs();
    reader.read(frame, layout);
    unchanged.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpuUnchanged.push_back(processCpuMs() - c0);
  }
  const Stats C = summarise(changed), F = summarise(perField), U = summarise(unchanged), R = summarise(renderings),
              CF = summarise(cpuPerField), CU = summarise(cpuUnchanged);
  const std::string frameSize = std::to_string(frames.front().cols) + "x" + std::to_string(frames.front().rows);
  if (o.json) {
    const auto line = [&](const std::string& impl, const Stats& s, int fields, double cpuMedian) {
      nlohmann::json j = {{"name", "ocr"},
                          {"impl", impl},
                          {"threads", 1},
                          {"median_ms", s.median},
                          {"p90_ms", s.p90},
                          {"cpu_median_ms", cpuMedian},
                          {"peak_rss_mb", peakRssMb()},
                          {"frame", {frames.front().cols, frames.front().rows}},
                          {"text_px", o.textPx},
                          {"fields", fields},
                          {"runs", o.runs}};
      if (impl == "tesseract-lstm changed field") j["renderings_median"] = R.median;
      std::cout << j.dump() << "\n";
    };
    line("tesseract-lstm changed field", F, 1, CF.median);
    line("tesseract-lstm changed frame", C, static_cast<int>(layout.fields.size()), CF.median * geometryFields);
    line("unchanged frame", U, static_cast<int>(layout.fields.size()), CU.median);
  } else {
    std::printf(
        "OCR read, simulated layout (%zu fields, %d of them SID/angles/zoom), %s frame, %d px text, %d runs, "
        "frames resident, 1 thread\n",
        layout.fields.size(), geometryFields, frameSize.c_str(), o.textPx, o.runs);
    std::printf(
        "  changed field    median %7.2f ms  p90 %7.2f ms  CPU median %7.2f ms  (%.0f renderings read, median)\n",
        F.median, F.p90, CF.median, R.median);
    std::printf("  changed frame    median %7.2f ms  p90 %7.2f ms  (every field read)\n", C.median, C.p90);
    std::printf(
        "  unchanged frame  median %7.3f ms  p90 %7.3f ms  CPU median %7.3f ms  (no recognition: the regions' "
        "pixels compared)\n",
        U.median, U.p90, CU.median);
    std::printf(
        "  (wall times on a loaded machine run far above the CPU times; the CPU time of one thread is what an "
        "idle core takes)\n");
  }
}

void addBenchOcr(CLI::App& bench) {
  auto o = std::make_shared<BenchOcrOptions>();
  auto* sub = bench.add_subcommand("ocr",
                                   "One OCR read of the monitor overlay: a changed field, a changed frame, an "
                                   "unchanged frame (frames resident)");
  sub->add_option("--runs", o->runs, "Frames read (each changed, then read again unchanged)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  sub->add_option("--text-px", o->textPx, "Text height, px")->capture_default_str()->check(CLI::Range(10, 28));
  sub->add_option("--tessdata", o->tessdata, "Tesseract's tessdata folder (default $TESSDATA_PREFIX, else Debian's)");
  sub->add_flag("--json", o->json, "Benchmark JSON lines on stdout (Docs/Formats.md); logs on stderr");
  sub->callback([o] { runBenchOcr(*o); });
}

const SubcommandRegistration regExperiment{"experiment", "monitor-ocr", &addMonitorOcrExperiment};
const SubcommandRegistration regBench{"bench", "ocr", &addBenchOcr};
} // namespace
} // namespace mtfn::cli

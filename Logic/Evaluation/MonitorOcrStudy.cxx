#include "Evaluation/MonitorOcrStudy.h"

#include "Core/Error.h"
#include "Simulation/MonitorFrameSimulator.h"

#include <chrono>
#include <cmath>
#include <map>
#include <random>

namespace mtfn {

std::vector<MonitorOcrCase> monitorOcrCases(bool full, std::uint64_t seed) {
  const std::vector<std::string> fonts = monitorFontFiles();
  if (fonts.empty()) throw InputError("no TrueType fonts found (install fonts-dejavu-core and fonts-liberation)");
  const std::vector<int> sizes = full ? std::vector<int>{10, 11, 12, 13, 14, 16, 18, 20, 22, 24, 26, 28}
                                      : std::vector<int>{10, 12, 14, 18, 22, 28};
  const std::vector<cv::Size> monitors{{1280, 1024}, {1920, 1080}, {1920, 1200}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  auto pick = [&](auto const& v) { return v[static_cast<size_t>(u(rng) * v.size()) % v.size()]; };
  std::vector<MonitorOcrCase> out;
  auto values = [&](MonitorOcrCase& c) {
    c.sidInCm = u(rng) < 0.7;
    c.sidMm = c.sidInCm ? 10.0 * std::round(80 + 40 * u(rng)) : std::round(800 + 400 * u(rng));
    // Angles shown with 0 or 1 decimal, both directions, zero included now and then.
    const bool decimal = u(rng) < 0.3;
    auto angle = [&](double range) {
      const double a = (2 * u(rng) - 1) * range;
      return decimal ? std::round(a * 10) / 10 : std::round(a);
    };
    c.primaryDeg = u(rng) < 0.05 ? 0 : angle(120);
    c.secondaryDeg = angle(45);
    c.german = u(rng) < 0.4;
    c.style = static_cast<int>(u(rng) * 3);
    c.seed = rng();
  };
  if (full) {
    for (const std::string& font : fonts)
      for (int px : sizes)
        for (bool dark : {true, false})
          for (int degrade = 0; degrade < 4; ++degrade) {
            MonitorOcrCase c;
            c.font = font;
            c.textPx = px;
            c.darkTheme = dark;
            c.monitor = pick(monitors);
            c.blurSigma = degrade == 1 || degrade == 3 ? 0.8 : 0;
            c.jpegQuality = degrade >= 2 ? 70 : 0;
            c.noiseSigma = degrade == 3 ? 3 : 0;
            c.scale = degrade == 2 ? 1.25 : degrade == 3 && px >= 14 ? 0.8 : 1;
            values(c);
            out.push_back(c);
          }
  } else {
    for (const std::string& font : fonts)
      for (int px : sizes) {
        MonitorOcrCase c;
        c.font = font;
        c.textPx = px;
        c.darkTheme = u(rng) < 0.6;
        c.monitor = pick(monitors);
        c.blurSigma = pick(std::vector<double>{0, 0, 0.6, 1.0});
        c.jpegQuality = pick(std::vector<int>{0, 0, 90, 70});
        c.noiseSigma = pick(std::vector<double>{0, 2, 4});
        c.scale = pick(std::vector<double>{1, 1, 0.9, 1.25});
        values(c);
        out.push_back(c);
      }
  }
  return out;
}

MonitorOcrOutcome runMonitorOcrCase(OverlayReader& reader, const MonitorLayout& layout, const cv::Mat& fluoro,
                                    const MonitorOcrCase& c) {
  MonitorFrameSpec spec;
  spec.width = c.monitor.width;
  spec.height = c.monitor.height;
  spec.darkTheme = c.darkTheme;
  spec.fontPath = c.font;
  spec.textPx = c.textPx;
  spec.blurSigma = c.blurSigma;
  spec.scale = c.scale;
  spec.noiseSigma = c.noiseSigma;
  spec.jpegQuality = c.jpegQuality;
  spec.seed = c.seed;
  spec.texts["sid"] = sidOverlayText(c.sidMm, c.sidInCm, c.style);
  spec.texts["primary"] = primaryOverlayText(c.primaryDeg, c.style);
  spec.texts["secondary"] = secondaryOverlayText(c.secondaryDeg, c.german, c.style);
  const SimulatedMonitorFrame frame = simulateMonitorFrame(fluoro, layout, spec);
  reader.reset();
  MonitorOcrOutcome o;
  o.c = c;
  const auto t0 = std::chrono::steady_clock::now();
  const MonitorReading r = reader.read(frame.bgr, layout);
  o.readMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::map<std::string, double> truth{{"sid", c.sidMm}, {"primary", c.primaryDeg}, {"secondary", c.secondaryDeg}};
  for (const auto& [name, value] : truth) {
    const FieldReading* f = r.field(name);
    if (!f) throw InputError("monitor OCR study: the layout has no field '" + name + "'");
    o.texts.push_back(f->rawText);
    o.confidences.push_back(f->confidence);
    o.minSymbolConfidences.push_back(f->minSymbolConfidence);
    std::string flags;
    for (const std::string& fl : f->flags) flags += (flags.empty() ? "" : ",") + fl;
    if (!f->valid) {
      ++o.flagged;
      o.verdicts.push_back(flags);
    } else if (f->value && std::abs(*f->value - value) < 1e-6) {
      ++o.correct;
      o.verdicts.push_back("right");
    } else {
      ++o.wrongValid;
      o.verdicts.push_back("WRONG");
    }
  }
  return o;
}

std::vector<MonitorOcrSummary> summarizeMonitorOcr(const std::vector<MonitorOcrOutcome>& outcomes) {
  std::vector<MonitorOcrSummary> s{{"< 10 px"}, {"10-13 px"}, {">= 14 px"}};
  for (const MonitorOcrOutcome& o : outcomes) {
    const double px = o.c.effectivePx();
    MonitorOcrSummary& g = px < 10 ? s[0] : px < 14 ? s[1] : s[2];
    ++g.frames;
    g.fields += o.correct + o.wrongValid + o.flagged;
    g.correct += o.correct;
    g.wrongValid += o.wrongValid;
    g.flagged += o.flagged;
  }
  return s;
}

} // namespace mtfn

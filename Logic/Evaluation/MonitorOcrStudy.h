#pragma once
// The monitor OCR study: simulated monitor frames (Simulation/MonitorFrameSimulator.h)
// across Debian TrueType fonts, text sizes 10-28 px, light and dark themes, blur, scaling,
// noise and JPEG, each read with a monitor layout (Monitor/OverlayReader.h) and compared
// with the values shown. The test suite runs the small set, `mtfn experiment monitor-ocr
// --full` the sweep (Docs/Monitor.md). Slicer-free and file-free.
#include "Monitor/MonitorLayout.h"
#include "Monitor/OverlayReader.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace mtfn {

struct MonitorOcrCase {
  cv::Size monitor{1280, 1024};
  std::string font;
  int textPx = 20;
  bool darkTheme = true;
  double blurSigma = 0, scale = 1, noiseSigma = 0;
  int jpegQuality = 0;
  std::uint64_t seed = 1;
  double sidMm = 1000, primaryDeg = 0, secondaryDeg = 0; ///< as shown (already rounded to the shown precision)
  bool sidInCm = true, german = false;
  int style = 0;
  /// The text's pixel height in the grabbed frame: textPx * scale.
  double effectivePx() const { return textPx * scale; }
};

/// The cases: `full` the sweep (every font x size x theme x degradations), else the small set
/// the tests use (every font and size, degradations drawn by seed).
std::vector<MonitorOcrCase> monitorOcrCases(bool full, std::uint64_t seed = 7);

struct MonitorOcrOutcome {
  MonitorOcrCase c;
  /// Per geometry field (sid, primary, secondary): read validly and right / validly but wrong
  /// / not valid (flagged).
  int correct = 0, wrongValid = 0, flagged = 0;
  std::vector<std::string> texts; ///< raw texts, for diagnostics
  std::vector<double> confidences, minSymbolConfidences;
  std::vector<std::string> verdicts; ///< per field: "right", "WRONG", or its flags
  double readMs = 0;                 ///< the read of all fields, first time (Tesseract ran)
};

/// Render and read one case with a fresh cache (reader.reset()). `layout` must have the
/// fields sid, primary and secondary; the monitor is rendered from it.
MonitorOcrOutcome runMonitorOcrCase(OverlayReader& reader, const MonitorLayout& layout, const cv::Mat& fluoroPicture,
                                    const MonitorOcrCase& c);

struct MonitorOcrSummary {
  std::string sizeClass; ///< "10-13 px", ">= 14 px", "< 10 px"
  int frames = 0, fields = 0, correct = 0, wrongValid = 0, flagged = 0;
  double correctFraction() const { return fields ? double(correct) / fields : 0; }
};

/// Outcomes grouped by the text's effective pixel height.
std::vector<MonitorOcrSummary> summarizeMonitorOcr(const std::vector<MonitorOcrOutcome>& outcomes);

} // namespace mtfn

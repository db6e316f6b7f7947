#pragma once
// Simulated grabbed C-arm monitor frames for the monitor tests: a fluoroscopic picture placed
// into a monitor (rectangular, or an image intensifier's circle), overlay text drawn into a
// monitor layout's regions with a Debian TrueType font at a given pixel height (OpenCV's
// FreeType renderer), light or dark theme, then blur, scaling, noise and JPEG compression
// as a frame grabber and a video link add them. The truth (regions, texts) comes with it.
#include "Monitor/MonitorLayout.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mtfn {

struct MonitorFrameSpec {
  int width = 1280, height = 1024; ///< the monitor as rendered, px (before `scale`)
  /// Where the fluoroscopic picture goes, px; empty: the layout's fluoro_region, else a square
  /// of 0.85 H at (0.03 W, 0.075 H).
  cv::Rect fluoroRect;
  bool circularField = false;        ///< an image intensifier: the picture is the inscribed circle
  bool darkTheme = true;             ///< dark: near-black background, light text; light: the reverse
  cv::Scalar textColour{-1, -1, -1}; ///< BGR; negative: the theme's default
  std::string fontPath;              ///< a TrueType file; empty: the first of monitorFontFiles()
  int textPx = 20;                   ///< FreeType pixel height of the text
  /// Text per layout field name (a field without text is left empty on the monitor).
  std::map<std::string, std::string> texts;
  /// Further text not in the layout (patient name, clock, dose): normalized region -> text.
  std::vector<std::pair<NormalizedRect, std::string>> decorations;
  double blurSigma = 0;  ///< px, Gaussian, before scaling
  double scale = 1;      ///< the grabbed frame's size over the rendered one
  double noiseSigma = 0; ///< grey levels, Gaussian, after scaling
  int jpegQuality = 0;   ///< 1..100, 0: no compression
  std::uint64_t seed = 1;
};

struct SimulatedMonitorFrame {
  cv::Mat bgr;                               ///< CV_8UC3, round(width * scale) x round(height * scale)
  cv::Rect fluoroRect;                       ///< px of the returned frame
  cv::Point2d circleCentre;                  ///< circular field only, px of the returned frame
  double circleRadius = 0;                   ///< px of the returned frame
  std::map<std::string, cv::Rect> textBoxes; ///< the drawn text's box per field, px of the returned frame
};

/// Render a frame. `fluoro` is a grey picture (CV_8U or CV_32F in 0..255) resized into the
/// fluoro rectangle. A text that does not fit its region, a missing font, a layout field
/// named in `texts` that the layout lacks: InputError.
SimulatedMonitorFrame simulateMonitorFrame(const cv::Mat& fluoro, const MonitorLayout& layout,
                                           const MonitorFrameSpec& spec);

/// Debian's TrueType fonts present on this machine, from fonts-dejavu-core and
/// fonts-liberation (sans, serif, mono; regular and bold).
std::vector<std::string> monitorFontFiles();

/// A fluoroscopy-like grey picture (CV_8U): smooth anatomy-like shading, a few dark round
/// and elongated structures, never uniform; deterministic in `seed`.
cv::Mat syntheticFluoroPicture(cv::Size size, std::uint64_t seed);

/// How a monitor shows the values. `german` uses KRA/KAU; `cm` shows the SID in cm.
std::string sidOverlayText(double sidMm, bool cm, int style = 0);
std::string primaryOverlayText(double deg, int style = 0);
std::string secondaryOverlayText(double deg, bool german, int style = 0);

} // namespace mtfn

#include "Simulation/MonitorFrameSimulator.h"

#include "Core/Error.h"

#include <opencv2/freetype.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

namespace mtfn {
namespace {

/// One FreeType face per font file, kept: loading a face costs more than drawing a line.
cv::freetype::FreeType2& fontFor(const std::string& path) {
  thread_local std::map<std::string, cv::Ptr<cv::freetype::FreeType2>> fonts;
  auto it = fonts.find(path);
  if (it == fonts.end()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw InputError("monitor simulator: font file " + path + " not found (install fonts-dejavu-core)");
    auto ft = cv::freetype::createFreeType2();
    ft->loadFontData(path, 0);
    it = fonts.emplace(path, ft).first;
  }
  return *it->second;
}

std::string number(double v, int decimals) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}

int decimalsOf(double v) { return std::abs(v - std::round(v)) < 1e-9 ? 0 : 1; }

} // namespace

std::vector<std::string> monitorFontFiles() {
  std::vector<std::string> out;
  for (const char* f :
       {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
        "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSerif.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Bold.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationMono-Regular.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSerif-Regular.ttf"}) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(f, ec)) out.push_back(f);
  }
  return out;
}

cv::Mat syntheticFluoroPicture(cv::Size size, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  cv::Mat img(size, CV_32F);
  // Smooth shading: a few broad Gaussian bumps over a ramp (body and air).
  const double cx = size.width * (0.3 + 0.4 * u(rng)), cy = size.height * (0.3 + 0.4 * u(rng));
  for (int r = 0; r < size.height; ++r) {
    float* p = img.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      const double dx = (c - cx) / size.width, dy = (r - cy) / size.height;
      p[c] = static_cast<float>(150 - 60 * std::exp(-(dx * dx + dy * dy) / 0.08) + 30 * double(c) / size.width);
    }
  }
  // Dark round (fiducial-like) and elongated (vessel-, wire-like) structures.
  const double s = std::min(size.width, size.height);
  for (int i = 0; i < 12; ++i) {
    const cv::Point2d centre(u(rng) * size.width, u(rng) * size.height);
    cv::circle(img, centre, std::max(2, int(s * (0.005 + 0.01 * u(rng)))), cv::Scalar(60 + 40 * u(rng)), cv::FILLED,
               cv::LINE_AA);
  }
  for (int i = 0; i < 4; ++i) {
    const cv::Point a(int(u(rng) * size.width), int(u(rng) * size.height));
    const cv::Point b(int(u(rng) * size.width), int(u(rng) * size.height));
    cv::line(img, a, b, cv::Scalar(90 + 30 * u(rng)), std::max(1, int(s * 0.006)), cv::LINE_AA);
  }
  cv::GaussianBlur(img, img, cv::Size(), std::max(0.8, s / 600.0));
  cv::Mat out;
  img.convertTo(out, CV_8U);
  return out;
}

std::string sidOverlayText(double sidMm, bool cm, int style) {
  const double v = cm ? sidMm / 10.0 : sidMm;
  const std::string n = number(v, decimalsOf(v)), unit = cm ? "cm" : "mm";
  switch (style % 3) {
    case 1: return "SID: " + n + " " + unit;
    case 2: return "SID " + n + unit;
    default: return "SID " + n + " " + unit;
  }
}

std::string primaryOverlayText(double deg, int style) {
  const std::string label = deg < 0 ? "RAO" : "LAO";
  const std::string n = number(std::abs(deg), decimalsOf(deg));
  switch (style % 3) {
    case 1: return label + " " + n;
    case 2: return n + "\xC2\xB0 " + label;
    default: return label + " " + n + "\xC2\xB0";
  }
}

std::string secondaryOverlayText(double deg, bool german, int style) {
  const std::string label = deg < 0 ? (german ? "KAU" : "CAU") : (german ? "KRA" : "CRA");
  const std::string n = number(std::abs(deg), decimalsOf(deg));
  switch (style % 3) {
    case 1: return label + " " + n;
    case 2: return n + "\xC2\xB0 " + label;
    default: return label + " " + n + "\xC2\xB0";
  }
}

SimulatedMonitorFrame simulateMonitorFrame(const cv::Mat& fluoro, const MonitorLayout& layout,
                                           const MonitorFrameSpec& spec) {
  if (spec.width < 64 || spec.height < 64) throw InputError("monitor simulator: frame smaller than 64 x 64 px");
  if (fluoro.empty() || fluoro.channels() != 1)
    throw InputError("monitor simulator: the fluoro picture must be one grey channel");
  if (!(spec.scale > 0.1 && spec.scale <= 4)) throw InputError("monitor simulator: scale must lie in (0.1, 4]");
  if (spec.jpegQuality < 0 || spec.jpegQuality > 100)
    throw InputError("monitor simulator: jpegQuality must lie in 0..100");
  const std::string problem = monitorLayoutProblem(layout);
  if (!problem.empty()) throw InputError("monitor simulator: layout: " + problem);
  const cv::Size size(spec.width, spec.height);

  cv::Rect fr = spec.fluoroRect;
  if (fr.empty()) {
    fr = layout.fluoroRegion ? pixelRegion(*layout.fluoroRegion, size, "layout fluoro_region")
                             : cv::Rect(int(0.03 * spec.width), int(0.075 * spec.height), int(0.85 * spec.height),
                                        int(0.85 * spec.height));
  }
  if ((fr & cv::Rect(0, 0, spec.width, spec.height)) != fr)
    throw InputError("monitor simulator: fluoroRect outside the frame");

  const cv::Scalar bg = spec.darkTheme ? cv::Scalar(12, 12, 12) : cv::Scalar(222, 222, 222);
  const cv::Scalar ink = spec.textColour[0] >= 0 ? spec.textColour
                         : spec.darkTheme        ? cv::Scalar(235, 235, 235)
                                                 : cv::Scalar(30, 20, 10);
  cv::Mat img(size, CV_8UC3, bg);

  cv::Mat pic8;
  if (fluoro.depth() == CV_8U) pic8 = fluoro;
  else fluoro.convertTo(pic8, CV_8U);
  cv::Mat pic;
  cv::resize(pic8, pic, fr.size(), 0, 0, cv::INTER_AREA);
  cv::Mat picBgr;
  cv::cvtColor(pic, picBgr, cv::COLOR_GRAY2BGR);
  SimulatedMonitorFrame out;
  if (spec.circularField) {
    const cv::Point2d c((fr.width - 1) / 2.0, (fr.height - 1) / 2.0);
    const double radius = std::min(fr.width, fr.height) / 2.0;
    cv::Mat roi = img(fr);
    for (int r = 0; r < fr.height; ++r)
      for (int col = 0; col < fr.width; ++col) {
        // Coverage of the pixel by the disc, linear across the edge (an anti-aliased edge).
        const double a = std::clamp(radius + 0.5 - std::hypot(col - c.x, r - c.y), 0.0, 1.0);
        if (a <= 0) continue;
        cv::Vec3b& d = roi.at<cv::Vec3b>(r, col);
        const cv::Vec3b s = picBgr.at<cv::Vec3b>(r, col);
        for (int k = 0; k < 3; ++k) d[k] = cv::saturate_cast<uchar>(a * s[k] + (1 - a) * d[k]);
      }
    out.circleCentre = {fr.x + c.x, fr.y + c.y};
    out.circleRadius = radius;
  } else {
    picBgr.copyTo(img(fr));
  }

  const std::string font =
      spec.fontPath.empty() ? (monitorFontFiles().empty() ? "" : monitorFontFiles().front()) : spec.fontPath;
  if (font.empty()) throw InputError("monitor simulator: no TrueType font found (install fonts-dejavu-core)");
  cv::freetype::FreeType2& ft = fontFor(font);
  auto draw = [&](const NormalizedRect& nr, const std::string& text, const std::string& what) {
    const cv::Rect r = pixelRegion(nr, size, what);
    int baseline = 0;
    const cv::Size ts = ft.getTextSize(text, spec.textPx, -1, &baseline);
    const int margin = std::max(2, spec.textPx / 4);
    if (ts.width + margin > r.width || ts.height > r.height)
      throw InputError("monitor simulator: " + what + ": \"" + text + "\" at " + std::to_string(spec.textPx) +
                       " px does not fit its region of " + std::to_string(r.width) + " x " + std::to_string(r.height) +
                       " px");
    const cv::Point org(r.x + margin, r.y + (r.height + ts.height) / 2);
    ft.putText(img, text, org, spec.textPx, ink, -1, cv::LINE_AA, true);
    return cv::Rect(org.x, org.y - ts.height, ts.width, ts.height + baseline);
  };
  for (const auto& [name, text] : spec.texts) {
    const MonitorField* f = layout.field(name);
    if (!f) throw InputError("monitor simulator: the layout has no field '" + name + "'");
    out.textBoxes[name] = draw(f->region, text, "field '" + name + "'");
  }
  for (const auto& [nr, text] : spec.decorations) draw(nr, text, "decoration \"" + text + "\"");

  if (spec.blurSigma > 0) cv::GaussianBlur(img, img, cv::Size(), spec.blurSigma);
  auto scaled = [&](double v) { return v * spec.scale; };
  out.fluoroRect = fr;
  if (spec.scale != 1) {
    cv::resize(img, img,
               cv::Size(int(std::lround(spec.width * spec.scale)), int(std::lround(spec.height * spec.scale))), 0, 0,
               spec.scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    auto sr = [&](const cv::Rect& r) {
      const int x0 = int(std::lround(scaled(r.x))), y0 = int(std::lround(scaled(r.y)));
      return cv::Rect(x0, y0, int(std::lround(scaled(r.x + r.width))) - x0,
                      int(std::lround(scaled(r.y + r.height))) - y0);
    };
    out.fluoroRect = sr(fr);
    for (auto& [name, box] : out.textBoxes) box = sr(box);
    // Pixel centres at integers: a point x maps to (x + 0.5) s - 0.5.
    out.circleCentre = {(out.circleCentre.x + 0.5) * spec.scale - 0.5, (out.circleCentre.y + 0.5) * spec.scale - 0.5};
    out.circleRadius = scaled(out.circleRadius);
  }
  if (spec.noiseSigma > 0) {
    cv::Mat noise(img.size(), CV_32FC3);
    cv::RNG rng(spec.seed * 0x9E3779B97F4A7C15ull + 1);
    rng.fill(noise, cv::RNG::NORMAL, 0, spec.noiseSigma);
    cv::Mat f;
    img.convertTo(f, CV_32FC3);
    f += noise;
    f.convertTo(img, CV_8UC3);
  }
  if (spec.jpegQuality > 0) {
    std::vector<uchar> buf;
    cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, spec.jpegQuality});
    img = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
  out.bgr = img;
  return out;
}

} // namespace mtfn

// Tesseract is given each field's text line normalised the way its LSTM reads best: dark
// ink on white, cropped to the ink with a margin and scaled to a cap height of about 36 px
// (small monitor text at 10-13 px is read poorly otherwise). Tesseract 5.3 spreads its
// LSTM over an OpenMP team, which costs more than it gains on a single line (about 6 ms
// with one thread, 30-45 ms with the default team; Docs/Monitor.md), so OpenMP is held to
// one thread before the engine starts.
#include "Monitor/OverlayReader.h"

#include "Core/Error.h"
#include "Monitor/FieldParsing.h"
#include "Monitor/MonitorCrop.h"

#include <leptonica/allheaders.h>
#include <tesseract/baseapi.h>
#include <tesseract/resultiterator.h>

#include <opencv2/imgproc.hpp>

#include <dlfcn.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <mutex>

namespace mtfn {

const FieldReading* MonitorReading::field(const std::string& name) const {
  for (const FieldReading& f : fields)
    if (f.name == name) return &f;
  return nullptr;
}

bool MonitorReading::geometryValid() const {
  bool sid = false, primary = false, secondary = false;
  for (const FieldReading& f : fields) {
    if (!f.valid) continue;
    sid |= f.kind == MonitorFieldKind::Sid;
    primary |= f.kind == MonitorFieldKind::Primary;
    secondary |= f.kind == MonitorFieldKind::Secondary;
  }
  return sid && primary && secondary;
}

std::string defaultTessdataDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("TESSDATA_PREFIX"); env && *env) return env;
  for (const char* d : {"/usr/share/tesseract-ocr/5/tessdata", "/usr/share/tesseract-ocr/4.00/tessdata"}) {
    std::error_code ec;
    if (fs::is_directory(d, ec)) return d;
  }
  return "";
}

namespace {

/// OMP_THREAD_LIMIT only works when set before libgomp starts, which happens when the
/// library is loaded, before any code of ours runs: so it is set for child processes and
/// for a libgomp loaded later, and the running one is serialised with max-active-levels 0
/// (OpenMP: regions beyond that many levels run with one thread). Looked up at run time
/// so that a Tesseract built without OpenMP needs nothing.
void limitOpenMPToOneThread() {
  static std::once_flag once;
  std::call_once(once, [] {
    setenv("OMP_THREAD_LIMIT", "1", 0);
    using SetLevels = void (*)(int);
    if (auto* f = reinterpret_cast<SetLevels>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"))) f(0);
  });
}

uint64_t fnv1a(const cv::Mat& g) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](uint64_t v) { h = (h ^ v) * 1099511628211ull; };
  mix(static_cast<uint64_t>(g.cols));
  mix(static_cast<uint64_t>(g.rows));
  for (int r = 0; r < g.rows; ++r) {
    const uchar* p = g.ptr<uchar>(r);
    for (int c = 0; c < g.cols; ++c) mix(p[c]);
  }
  return h;
}

/// Pixels that differ only by grabber noise or compression count as unchanged: a changed
/// digit alters dozens of pixels by far more than 40 grey levels.
bool sameContent(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) return false;
  cv::Mat d;
  cv::absdiff(a, b, d);
  if (cv::mean(d)[0] > 2.0) return false;
  return cv::countNonZero(d > 40) <= std::max(2, static_cast<int>(0.001 * d.total()));
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

struct Prepared {
  bool absent = true;
  cv::Mat line;   ///< CV_8U, dark ink on white, padded, cap height about 36 px
  cv::Mat second; ///< the same line binarised at mid-contrast, cap height about 26 px
  cv::Rect inkBox;
};

Prepared prepareLine(const cv::Mat& grey) {
  Prepared p;
  if (grey.rows < 4 || grey.cols < 4) return p;
  cv::Mat bin;
  const double t = cv::threshold(grey, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  const int bright = cv::countNonZero(bin);
  const bool darkBackground = bright < static_cast<int>(grey.total()) - bright;
  cv::Mat ink = darkBackground ? bin : ~bin;
  const double inkMean = cv::mean(grey, ink)[0], bgMean = cv::mean(grey, ~ink)[0];
  if (std::abs(bgMean - inkMean) < 25 || cv::countNonZero(ink) < 6) return p;
  (void)t;
  // Specks of one or two pixels (noise) do not make the ink box.
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(ink, labels, stats, centroids, 8, CV_32S);
  cv::Rect box;
  int kept = 0;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < 3) continue;
    const cv::Rect b(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    box = kept++ ? (box | b) : b;
  }
  if (!kept || box.height < 4) return p;
  p.inkBox = box;
  const int margin = std::max(2, box.height / 4);
  const cv::Rect padded = (box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
                          cv::Rect(0, 0, grey.cols, grey.rows);
  // Dark ink on white; the grey levels kept (Tesseract binarises better than a fixed cut).
  cv::Mat g = grey(padded).clone();
  if (darkBackground) g = 255 - g;
  const double scale = std::clamp(30.0 / box.height, 0.5, 6.0);
  cv::Mat big;
  cv::resize(g, big, cv::Size(), scale, scale, scale > 1 ? cv::INTER_CUBIC : cv::INTER_AREA);
  cv::copyMakeBorder(big, p.line, 12, 12, 12, 12, cv::BORDER_CONSTANT, cv::Scalar(darkBackground ? 255 - bgMean : bgMean));
  // The second rendering: larger, linear interpolation, so its errors differ from the first's.
  const double scale2 = std::clamp(44.0 / box.height, 0.5, 8.0);
  cv::Mat other;
  cv::resize(g, other, cv::Size(), scale2, scale2, scale2 > 1 ? cv::INTER_LINEAR : cv::INTER_AREA);
  cv::copyMakeBorder(other, p.second, 16, 16, 16, 16, cv::BORDER_CONSTANT, cv::Scalar(darkBackground ? 255 - bgMean : bgMean));
  p.absent = false;
  return p;
}

struct FieldCache {
  bool valid = false;
  uint64_t hash = 0;
  cv::Mat grey;
  FieldReading reading;
  std::optional<double> lastGood;
};

} // namespace

struct OverlayReader::Impl {
  OverlayReaderOptions options;
  tesseract::TessBaseAPI api;
  std::map<std::string, FieldCache> cache;
  long recognitions = 0;
};

OverlayReader::OverlayReader(const OverlayReaderOptions& options) : impl_(std::make_unique<Impl>()) {
  namespace fs = std::filesystem;
  impl_->options = options;
  if (impl_->options.tessdataDir.empty()) impl_->options.tessdataDir = defaultTessdataDir();
  const std::string& dir = impl_->options.tessdataDir;
  if (dir.empty())
    throw InputError("no tessdata folder found (install tesseract-ocr-eng, or set TESSDATA_PREFIX or --tessdata)");
  std::string langs = impl_->options.language;
  for (size_t b = 0; b <= langs.size();) {
    const size_t e = std::min(langs.find('+', b), langs.size());
    const std::string lang = langs.substr(b, e - b);
    const fs::path file = fs::path(dir) / (lang + ".traineddata");
    std::error_code ec;
    if (lang.empty() || !fs::is_regular_file(file, ec))
      throw InputError("tessdata: " + file.string() + " not found (install tesseract-ocr-" +
                       (lang.empty() ? std::string("eng") : lang) + ", or give another tessdata folder)");
    b = e + 1;
  }
  limitOpenMPToOneThread();
  if (impl_->api.Init(dir.c_str(), langs.c_str(), tesseract::OEM_LSTM_ONLY) != 0)
    throw InputError("tessdata: Tesseract could not start with language '" + langs + "' from " + dir);
  impl_->api.SetPageSegMode(tesseract::PSM_SINGLE_LINE);
  impl_->api.SetVariable("debug_file", "/dev/null");
}

OverlayReader::~OverlayReader() { impl_->api.End(); }

const OverlayReaderOptions& OverlayReader::options() const { return impl_->options; }
long OverlayReader::recognitions() const { return impl_->recognitions; }
void OverlayReader::reset() { impl_->cache.clear(); }

LineRead OverlayReader::readLine(const cv::Mat& greyRegion, const std::string& whitelist, bool secondOpinion) {
  if (greyRegion.type() != CV_8UC1) throw InputError("readLine needs a CV_8U grey region");
  LineRead r;
  const Prepared p = prepareLine(greyRegion);
  r.inkBox = p.inkBox;
  if (p.absent) {
    r.absent = true;
    return r;
  }
  tesseract::TessBaseAPI& api = impl_->api;
  api.SetVariable("tessedit_char_whitelist", whitelist.c_str());
  auto recognise = [&](const cv::Mat& line, std::string& text, double& confidence, double& minSymbol) {
    api.SetImage(line.data, line.cols, line.rows, 1, static_cast<int>(line.step));
    api.SetSourceResolution(300);
    ++impl_->recognitions;
    std::unique_ptr<char[]> t(api.GetUTF8Text());
    text = trim(t ? t.get() : "");
    confidence = std::max(0, api.MeanTextConf());
    minSymbol = text.empty() ? 0 : 100;
    std::unique_ptr<tesseract::ResultIterator> it(api.GetIterator());
    if (it && !text.empty()) {
      do {
        minSymbol = std::min(minSymbol, static_cast<double>(it->Confidence(tesseract::RIL_SYMBOL)));
      } while (it->Next(tesseract::RIL_SYMBOL));
    }
    api.Clear();
  };
  recognise(p.line, r.text, r.confidence, r.minSymbolConfidence);
  if (secondOpinion) recognise(p.second, r.secondText, r.secondConfidence, r.secondMinSymbolConfidence);
  return r;
}

MonitorReading OverlayReader::read(const cv::Mat& frame, const MonitorLayout& layout) {
  const std::string problem = monitorLayoutProblem(layout);
  if (!problem.empty()) throw InputError("monitor layout: " + problem);
  const cv::Mat grey = monitorGrey(frame);
  MonitorReading out;
  for (const MonitorField& f : layout.fields) {
    const cv::Rect region = pixelRegion(f.region, grey.size(), "monitor layout field '" + f.name + "' region");
    const cv::Mat g = grey(region);
    FieldCache& c = impl_->cache[f.name];
    const uint64_t h = fnv1a(g);
    FieldReading fr;
    if (c.valid && c.reading.region == region && (h == c.hash || sameContent(g, c.grey))) {
      fr = c.reading;
      fr.reread = false;
    } else {
      fr.name = f.name;
      fr.kind = f.kind;
      fr.region = region;
      const bool geometry = f.kind != MonitorFieldKind::Extra;
      const LineRead line = readLine(g, f.whitelist.empty() ? defaultFieldWhitelist(f.kind) : f.whitelist, geometry);
      fr.rawText = line.text;
      fr.confidence = line.confidence;
      fr.minSymbolConfidence = line.minSymbolConfidence;
      if (line.absent || line.text.empty()) {
        fr.flags.push_back("absent");
      } else {
        const ParsedField parsed = parseFieldText(f, line.text);
        if (!parsed.flag.empty()) fr.flags.push_back(parsed.flag);
        bool agreed = true;
        if (geometry && parsed.flag.empty()) {
          // Two renderings of the line must give the same value: a misread digit under blur
          // or at 10 px rarely repeats in both, and a wrong value must never pass as valid.
          agreed = confirmsReading(f, parsed, line.secondText);
          fr.confidence = std::min(line.confidence, line.secondConfidence);
          fr.minSymbolConfidence = std::min(line.minSymbolConfidence, line.secondMinSymbolConfidence);
          if (!agreed) fr.flags.push_back("disagreement");
        }
        const bool confident = fr.confidence >= impl_->options.minConfidence &&
                               fr.minSymbolConfidence >= impl_->options.minSymbolConfidence;
        if (parsed.flag.empty() && agreed && !confident) fr.flags.push_back("low_confidence");
        if (parsed.flag.empty() && agreed && confident && (parsed.value || f.kind == MonitorFieldKind::Extra)) {
          fr.valid = true;
          fr.value = parsed.value;
          if (parsed.value) c.lastGood = parsed.value;
        }
      }
      if (!fr.valid && c.lastGood) {
        fr.value = c.lastGood;
        fr.held = true;
        fr.flags.push_back("held_last_good");
      }
      c.valid = true;
      c.hash = h;
      c.grey = g.clone();
      c.reading = fr;
    }
    for (const std::string& flag : fr.flags) out.flags.push_back(f.name + ":" + flag);
    if (fr.value) {
      switch (f.kind) {
      case MonitorFieldKind::Sid: out.sidMm = fr.value; break;
      case MonitorFieldKind::Primary: out.primaryDeg = fr.value; break;
      case MonitorFieldKind::Secondary: out.secondaryDeg = fr.value; break;
      case MonitorFieldKind::Zoom: out.zoomMm = fr.value; break;
      case MonitorFieldKind::Extra: break;
      }
    }
    out.fields.push_back(std::move(fr));
  }
  return out;
}

} // namespace mtfn

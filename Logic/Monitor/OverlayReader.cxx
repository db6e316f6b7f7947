// Tesseract is given each field's text line normalised the way its LSTM reads best: dark
// ink on white (the polarity from the region's histogram), cropped to the ink with a
// margin, the contrast stretched, scaled to a cap height of 28-40 px with a white border
// (small monitor text at 10-13 px is read poorly otherwise), in several renderings whose
// agreement decides, each checked against the ink (Docs/Monitor.md). Tesseract 5.3 spreads its
// LSTM over an OpenMP team, which costs more than it gains on a single line (about 6 ms
// with one thread, 30-45 ms with the default team; Docs/Monitor.md), so OpenMP is held to
// one thread before the engine starts.
#include "Monitor/OverlayReader.h"

#include "Core/Error.h"
#include "Monitor/FieldParsing.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/TextInkCheck.h"

#include <leptonica/allheaders.h>
#include <tesseract/baseapi.h>
#include <tesseract/resultiterator.h>

#include <opencv2/imgproc.hpp>

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <regex>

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

/// A text line normalised once: dark ink on white, the ink's box with a margin, at the
/// frame's scale, in two contrast stretches (background mean 255 in both).
struct Prepared {
  bool absent = true;
  /// The darkest ink (its 5th percentile) at 0: the strokes keep their blurred profile, so
  /// that a dotted zero's ring, a point beside a digit stay apart (Tesseract binarises it).
  cv::Mat profile;
  /// The ink's mean at 0: bold and saturated, a faint point as dark as a stroke (the point
  /// check's view, Monitor/TextInkCheck.h).
  cv::Mat saturated;
  int inkHeight = 0; ///< px of the frame: the ink box's height, about the cap height
  cv::Rect inkBox;
  /// Decimal-point marks, px of the prepared line (x, width), and the cap height they were
  /// found with; from a rendering of `saturated` at a cap height of kPointCheckCap.
  std::vector<cv::Rect2d> pointMarks;
  double pointMarkCap = 0;
  cv::Mat check;                  ///< that rendering (the digit-shape check's view)
  std::vector<cv::Rect2d> glyphs; ///< its tall glyphs, px of the prepared line (x, width)
  double checkScale = 1;
};

/// The renderings of a prepared line Tesseract is shown in turn, each with errors of its own:
/// different cap heights and interpolations, one whose strokes are thickened (thin fonts
/// fade under blur and JPEG). Tesseract's LSTM reads best at a cap height of 30-40 px.
/// Measured on the held-out sample's 10-13 px fields (Docs/Monitor.md): the profile stretch
/// with Lanczos reads 93 % of them right alone, the ink-mean stretch with cubic 89 %; the
/// second rendering is the latter all the same, since the two misread differently, and a
/// value needs two renderings that agree.
constexpr int kRenderings = 5;
struct RenderingSpec {
  double capPx;
  int interpolation;
  bool thicken;
  bool saturated; ///< the ink's mean at 0 (Prepared::saturated) instead of the profile
};
constexpr RenderingSpec kRendering[kRenderings] = {{34, cv::INTER_LANCZOS4, false, false},
                                                   {34, cv::INTER_CUBIC, false, true},
                                                   {30, cv::INTER_LANCZOS4, false, false},
                                                   {40, cv::INTER_CUBIC, false, false},
                                                   {38, cv::INTER_LANCZOS4, true, false}};
constexpr double kPointCheckCap = 34;
constexpr int kBorderPx = 10;

double renderingScale(const Prepared& p, double capPx) { return std::clamp(capPx / p.inkHeight, 0.5, 8.0); }

cv::Mat scaledWithBorder(const cv::Mat& line, double scale, int interpolation) {
  cv::Mat big;
  cv::resize(line, big, cv::Size(), scale, scale, scale <= 1 ? cv::INTER_AREA : interpolation);
  cv::Mat out;
  cv::copyMakeBorder(big, out, kBorderPx, kBorderPx, kBorderPx, kBorderPx, cv::BORDER_CONSTANT, cv::Scalar(255));
  return out;
}

cv::Mat rendering(const Prepared& p, int i) {
  const RenderingSpec& s = kRendering[i];
  cv::Mat out = scaledWithBorder(s.saturated ? p.saturated : p.profile, renderingScale(p, s.capPx), s.interpolation);
  if (s.thicken) cv::erode(out, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  return out;
}

/// The line's ink boxes (x and width only) in the coordinates of a rendering scaled by s,
/// where its symbol boxes are.
std::vector<cv::Rect> inRendering(const std::vector<cv::Rect2d>& boxes, double s) {
  std::vector<cv::Rect> out;
  for (const cv::Rect2d& b : boxes)
    out.emplace_back(cvRound(b.x * s) + kBorderPx, 0, std::max(1, cvRound(b.width * s)), 1);
  return out;
}

/// Whether rendering i's text has a '.', ',' or ':' over each of the line's point marks.
bool pointMarksRead(const Prepared& p, int i, const std::vector<SymbolRead>& symbols) {
  const double s = renderingScale(p, kRendering[i].capPx);
  return everyPointMarkRead(inRendering(p.pointMarks, s), p.pointMarkCap * s, symbols);
}

/// Whether every 6 and 9 rendering i's text has lies over a glyph open where that digit is.
bool digitShapesAgree(const Prepared& p, int i, const std::vector<SymbolRead>& symbols) {
  const double s = renderingScale(p, kRendering[i].capPx);
  const auto toCheck = [&](int x) { return cvRound((x - kBorderPx) / s * p.checkScale) + kBorderPx; };
  for (const SymbolRead& sym : symbols) {
    const int x0 = toCheck(sym.box.x), x1 = toCheck(sym.box.x + sym.box.width);
    if (!digitShapeAgrees(p.check, cv::Rect(x0, 0, std::max(1, x1 - x0), p.check.rows), sym.text)) return false;
  }
  return true;
}

/// Whether every tall glyph of the line lies under a letter or digit of rendering i's text.
bool everyGlyphRead(const Prepared& p, int i, const std::vector<SymbolRead>& symbols) {
  const double s = renderingScale(p, kRendering[i].capPx);
  return mtfn::everyGlyphRead(inRendering(p.glyphs, s), p.pointMarkCap * s, symbols);
}

/// The ink checks of Monitor/TextInkCheck.h on rendering i's text.
void checkInk(const Prepared& p, int i, LineText& t) {
  t.everyGlyphRead = everyGlyphRead(p, i, t.symbols);
  t.pointMarksRead = pointMarksRead(p, i, t.symbols);
  t.digitShapesAgree = digitShapesAgree(p, i, t.symbols);
}

Prepared prepareLine(const cv::Mat& grey) {
  Prepared p;
  if (grey.rows < 4 || grey.cols < 4) return p;
  cv::Mat bin;
  cv::threshold(grey, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  // The background is the larger class: the polarity follows from the histogram.
  const int bright = cv::countNonZero(bin);
  const bool darkBackground = bright < static_cast<int>(grey.total()) - bright;
  cv::Mat ink = darkBackground ? bin : ~bin;
  const double inkMean = cv::mean(grey, ink)[0], bgMean = cv::mean(grey, ~ink)[0];
  if (std::abs(bgMean - inkMean) < 25 || cv::countNonZero(ink) < 6) return p;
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
  p.inkHeight = box.height;
  const int margin = std::max(2, box.height / 4);
  const cv::Rect padded =
      (box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) & cv::Rect(0, 0, grey.cols, grey.rows);
  cv::Mat g;
  grey(padded).convertTo(g, CV_32F);
  // Either polarity: ink -> 0, background mean -> 255.
  const auto stretched = [&](double inkLevel) {
    cv::Mat out;
    cv::Mat((g - inkLevel) * (255.0 / (bgMean - inkLevel))).convertTo(out, CV_8U);
    return out;
  };
  p.saturated = stretched(inkMean);
  std::vector<float> inkLevels;
  const cv::Mat inkPadded = ink(padded);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (inkPadded.at<uchar>(r, c)) inkLevels.push_back(g.at<float>(r, c));
  const size_t k = inkLevels.size() / 20; // the 5th percentile from the ink's side
  if (darkBackground) std::nth_element(inkLevels.begin(), inkLevels.begin() + k, inkLevels.end(), std::greater<>());
  else std::nth_element(inkLevels.begin(), inkLevels.begin() + k, inkLevels.end());
  p.profile = stretched(inkLevels[k]);
  // The point marks once per line, on a bold view at a fixed scale, mapped to every rendering.
  const double checkScale = p.checkScale = renderingScale(p, kPointCheckCap);
  const cv::Mat check = p.check = scaledWithBorder(p.saturated, checkScale, cv::INTER_CUBIC);
  p.pointMarkCap = pointMarkCapHeight(check) / checkScale;
  for (const cv::Rect& g : tallGlyphs(check))
    p.glyphs.emplace_back((g.x - kBorderPx) / checkScale, 0, g.width / checkScale, 1);
  for (const cv::Rect& m : decimalPointMarks(check))
    p.pointMarks.emplace_back((m.x - kBorderPx) / checkScale, (m.y - kBorderPx) / checkScale, m.width / checkScale,
                              m.height / checkScale);
  p.absent = false;
  return p;
}

/// The value of a geometry field decided from its renderings, read one after another until
/// two confident ones agree (then no more are needed) or two disagree (then none can be
/// trusted). A rendering agrees when it parses to the same value, or when it holds the same
/// number, label and unit tokens with other letters misread (confirmsReading). A wrong value
/// thus needs two renderings that misread it the same way while no other rendering reads a
/// different plausible value.
struct Decision {
  std::optional<double> value;
  std::string flag; ///< "" when decided
  LineText first;   ///< the first rendering's text (the field's raw text)
  double confidence = 0, minSymbolConfidence = 0;
  int renderings = 0;
};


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
  /// One rendering through Tesseract (the whitelist set beforehand).
  LineText recognise(const cv::Mat& line);
  /// A field's value from as many renderings as it takes (at most kRenderings).
  Decision decide(const MonitorField& f, const cv::Mat& grey);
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
  // No dictionaries: overlay text is labels and numbers, and a word list only pulls digits
  // towards words. They must be off at Init (they are loaded then).
  const std::vector<std::string> names{"load_system_dawg", "load_freq_dawg",    "load_punc_dawg",
                                       "load_number_dawg", "load_unambig_dawg", "load_bigram_dawg"};
  const std::vector<std::string> values(names.size(), "F");
  if (impl_->api.Init(dir.c_str(), langs.c_str(), tesseract::OEM_LSTM_ONLY, nullptr, 0, &names, &values, false) != 0)
    throw InputError("tessdata: Tesseract could not start with language '" + langs + "' from " + dir);
  impl_->api.SetVariable("debug_file", "/dev/null");
  // Each symbol's rival candidates, for the digit-ambiguity test (OverlayReaderOptions).
  impl_->api.SetVariable("lstm_choice_mode", "2");
}

OverlayReader::~OverlayReader() { impl_->api.End(); }

const OverlayReaderOptions& OverlayReader::options() const { return impl_->options; }
long OverlayReader::recognitions() const { return impl_->recognitions; }
void OverlayReader::reset() { impl_->cache.clear(); }

LineText OverlayReader::Impl::recognise(const cv::Mat& line) {
  LineText r;
  for (tesseract::PageSegMode mode : {tesseract::PSM_SINGLE_LINE, tesseract::PSM_RAW_LINE}) {
    // A bold font under blur can make the single-line layout analysis drop every blob; the
    // raw-line mode skips that analysis (its text has more stray marks, so it comes second).
    api.SetPageSegMode(mode);
    api.SetImage(line.data, line.cols, line.rows, 1, static_cast<int>(line.step));
    api.SetSourceResolution(300);
    ++recognitions;
    std::unique_ptr<char[]> t(api.GetUTF8Text());
    r.text = trim(t ? t.get() : "");
    if (!r.text.empty()) break;
  }
  r.confidence = std::max(0, api.MeanTextConf());
  r.minSymbolConfidence = r.text.empty() ? 0 : 100;
  r.minDigitConfidence = r.minLetterConfidence = 100;
  std::unique_ptr<tesseract::ResultIterator> it(api.GetIterator());
  if (it && !r.text.empty()) {
    do {
      const double c = it->Confidence(tesseract::RIL_SYMBOL);
      r.minSymbolConfidence = std::min(r.minSymbolConfidence, c);
      std::unique_ptr<char[]> sym(it->GetUTF8Text(tesseract::RIL_SYMBOL));
      const unsigned char ch = sym && sym[0] ? static_cast<unsigned char>(sym[0]) : 0;
      int left = 0, top = 0, right = 0, bottom = 0; // for the ink checks (Monitor/TextInkCheck.h)
      it->BoundingBox(tesseract::RIL_SYMBOL, &left, &top, &right, &bottom);
      r.symbols.push_back({sym ? sym.get() : "", c, cv::Rect(left, top, right - left, bottom - top)});
      if (std::isdigit(ch) || ch == '.' || ch == ',' || ch == '+' || ch == '-') {
        r.minDigitConfidence = std::min(r.minDigitConfidence, c);
        // The LSTM's other candidates for this symbol (lstm_choice_mode 2), best first.
        tesseract::ChoiceIterator choice(*it);
        double best = -1;
        do {
          const char* alt = choice.GetUTF8Text();
          const double ac = choice.Confidence();
          if (best < 0) {
            best = std::max(ac, 1e-6);
            continue;
          }
          const unsigned char a = alt && alt[0] ? static_cast<unsigned char>(alt[0]) : 0;
          if ((std::isdigit(a) || a == '.' || a == ',') && a != ch)
            r.digitAmbiguity = std::max(r.digitAmbiguity, ac / best);
        } while (choice.Next());
      } else if (std::isalpha(ch)) r.minLetterConfidence = std::min(r.minLetterConfidence, c);
    } while (it->Next(tesseract::RIL_SYMBOL));
  }
  api.Clear();
  return r;
}

LineRead OverlayReader::readLine(const cv::Mat& greyRegion, const std::string& whitelist, int renderings) {
  if (greyRegion.type() != CV_8UC1) throw InputError("readLine needs a CV_8U grey region");
  if (renderings < 1 || renderings > kRenderings)
    throw InputError("readLine: renderings must lie in 1.." + std::to_string(kRenderings));
  LineRead r;
  const Prepared p = prepareLine(greyRegion);
  r.inkBox = p.inkBox;
  if (p.absent) {
    r.absent = true;
    return r;
  }
  impl_->api.SetVariable("tessedit_char_whitelist", whitelist.c_str());
  for (int i = 0; i < renderings; ++i) {
    r.readings.push_back(impl_->recognise(rendering(p, i)));
    checkInk(p, i, r.readings.back());
  }
  r.text = r.readings.front().text;
  r.confidence = r.readings.front().confidence;
  r.minSymbolConfidence = r.readings.front().minSymbolConfidence;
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
      fr.renderingsRead = 0;
    } else {
      fr.name = f.name;
      fr.kind = f.kind;
      fr.region = region;
      const Decision d = impl_->decide(f, g);
      fr.rawText = d.first.text;
      fr.confidence = d.confidence;
      fr.minSymbolConfidence = d.minSymbolConfidence;
      fr.renderingsRead = d.renderings;
      if (!d.flag.empty()) fr.flags.push_back(d.flag);
      if (d.flag.empty() && (d.value || f.kind == MonitorFieldKind::Extra)) {
        fr.valid = true;
        fr.value = d.value;
        if (d.value) c.lastGood = d.value;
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

Decision OverlayReader::Impl::decide(const MonitorField& f, const cv::Mat& g) {
  Decision d;
  const Prepared p = prepareLine(g);
  if (p.absent) {
    d.flag = "absent";
    return d;
  }
  api.SetVariable("tessedit_char_whitelist",
                  (f.whitelist.empty() ? defaultFieldWhitelist(f.kind) : f.whitelist).c_str());
  const bool geometry = f.kind != MonitorFieldKind::Extra;
  const bool angle = f.kind == MonitorFieldKind::Primary || f.kind == MonitorFieldKind::Secondary;
  const auto confident = [&](const LineText& t) {
    const double symbols = angle ? std::min(t.minDigitConfidence, t.minLetterConfidence) : t.minDigitConfidence;
    return t.confidence >= options.minConfidence && symbols >= options.minSymbolConfidence &&
           t.digitAmbiguity < options.maxDigitAmbiguity;
  };
  d.first = recognise(rendering(p, 0));
  checkInk(p, 0, d.first);
  d.renderings = 1;
  d.confidence = d.first.confidence;
  d.minSymbolConfidence = d.first.minSymbolConfidence;
  if (d.first.text.empty()) {
    d.flag = "absent";
    return d;
  }
  const ParsedField firstParse = parseFieldText(f, d.first.text);
  if (!geometry) { // extra fields: one reading, its text (and a value when the pattern yields one)
    d.flag = firstParse.flag;
    if (d.flag.empty() && !confident(d.first)) d.flag = "low_confidence";
    if (d.flag.empty()) d.value = firstParse.value;
    return d;
  }
  // Candidates: each distinct plausible value read, with its parse and its confident votes.
  struct Candidate {
    ParsedField parsed;
    int votes = 0, lowConfidence = 0;
    double confidence = 100, minSymbol = 100;
  };
  std::vector<Candidate> candidates;
  std::vector<std::string> seen{normalizeOverlayText(d.first.text)};
  std::vector<LineText> unparsed; // may confirm a value a later rendering parses
  const auto count = [&](Candidate& into, const LineText& t) {
    if (!confident(t)) {
      ++into.lowConfidence;
      return;
    }
    ++into.votes;
    into.confidence = std::min(into.confidence, t.confidence);
    into.minSymbol = std::min(into.minSymbol, t.minSymbolConfidence);
  };
  bool droppedPoint = false, wrongShape = false, droppedGlyph = false;
  const auto vote = [&](const LineText& t, const ParsedField& parsed) {
    Candidate* into = nullptr;
    // The ink contradicts the text (a point it lacks, a 6 where the glyph is closed): this
    // rendering's number is wrong, whatever the others read.
    droppedPoint |= !t.pointMarksRead;
    wrongShape |= !t.digitShapesAgree;
    droppedGlyph |= !t.everyGlyphRead;
    if (!t.pointMarksRead || !t.digitShapesAgree || !t.everyGlyphRead) return;
    if (parsed.value) {
      for (Candidate& c : candidates)
        if (*c.parsed.value == *parsed.value) into = &c;
      if (!into) {
        candidates.push_back({parsed});
        into = &candidates.back();
        // Not parsed: a text still confirms a value whose number, label and unit it holds.
        for (const LineText& u : unparsed)
          if (confirmsReading(f, parsed, u.text)) count(*into, u);
      }
      count(*into, t);
      return;
    }
    for (Candidate& c : candidates)
      if (confirmsReading(f, c.parsed, t.text)) into = &c;
    if (!into) {
      unparsed.push_back(t);
      return;
    }
    count(*into, t);
  };
  // The unparsed renderings that confirm no value are evidence too: one that reads other
  // digits (an implausible number, "962" where another reads "62") contradicts the value, and
  // one that reads no digit at all means the digits are hard to see, so each such rendering
  // asks for one more agreeing vote.
  const auto numbersIn = [](const std::string& text) {
    std::vector<std::string> out;
    static const std::regex number("[0-9]+(?:\\.[0-9]+)?");
    const std::string t = normalizeOverlayText(text);
    for (auto it = std::sregex_iterator(t.begin(), t.end(), number); it != std::sregex_iterator(); ++it)
      out.push_back(it->str());
    return out;
  };
  const auto state = [&](int& need) {
    need = 2;
    bool conflict = candidates.size() > 1;
    for (const LineText& u : unparsed) {
      const std::vector<std::string> numbers = numbersIn(u.text);
      if (numbers.empty()) {
        ++need;
        continue;
      }
      if (candidates.size() == 1 && !confirmsReading(f, candidates[0].parsed, u.text) &&
          std::find(numbers.begin(), numbers.end(), candidates[0].parsed.numberText) == numbers.end())
        conflict = true;
    }
    return conflict;
  };
  vote(d.first, firstParse);
  int need = 2;
  bool conflict = false;
  for (int i = 1; i < kRenderings; ++i) {
    LineText t = recognise(rendering(p, i));
    checkInk(p, i, t);
    ++d.renderings;
    const ParsedField parsed = parseFieldText(f, t.text);
    vote(t, parsed);
    conflict = state(need);
    if (conflict) break; // two values read: neither can be trusted
    if (!candidates.empty() && candidates[0].votes >= need) break;
    // The same implausible or unparsed text twice: more renderings rarely change it.
    const std::string n = normalizeOverlayText(t.text);
    if (candidates.empty() && std::find(seen.begin(), seen.end(), n) != seen.end()) break;
    seen.push_back(n);
  }
  if (!conflict && candidates.size() == 1 && candidates[0].votes >= need) {
    d.value = candidates[0].parsed.value;
    d.confidence = candidates[0].confidence;
    d.minSymbolConfidence = candidates[0].minSymbol;
    return d;
  }
  if (conflict) d.flag = "disagreement";
  else if (droppedPoint && candidates.empty()) d.flag = "dropped_point";
  else if (wrongShape && candidates.empty()) d.flag = "digit_shape";
  else if (droppedGlyph && candidates.empty()) d.flag = "dropped_glyph";
  else if (candidates.size() == 1)
    d.flag = candidates[0].votes + candidates[0].lowConfidence >= need ? "low_confidence" : "disagreement";
  else d.flag = firstParse.flag.empty() ? "unparsed" : firstParse.flag;
  return d;
}

} // namespace mtfn

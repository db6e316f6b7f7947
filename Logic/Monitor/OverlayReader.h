#pragma once
// Overlay text of a grabbed C-arm monitor frame read by OCR (Tesseract's C++ API), field by
// field of a monitor layout: one long-lived engine, tight regions, a character whitelist,
// single-line segmentation, and a region read again only when its pixels changed. Each
// field keeps its last good value, reported with a flag when a read fails or is implausible.
// Not thread-safe: one reader per thread (Tesseract's engine is not shareable either).
#include "Monitor/MonitorLayout.h"

#include <opencv2/core.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

struct FieldReading {
  std::string name;
  MonitorFieldKind kind = MonitorFieldKind::Extra;
  cv::Rect region;     ///< px of the frame
  std::string rawText; ///< what Tesseract returned, trimmed ("" when nothing)
  /// mm (SID, zoom) or degrees (LAO > 0, CRA > 0). Present when valid, or when held (the
  /// last good value, this read having failed).
  std::optional<double> value;
  bool valid = false;             ///< the value was read from this frame's text and is plausible
  bool held = false;              ///< the value is the last good one; this frame's read failed
  bool reread = true;             ///< false: the region's pixels were unchanged, the earlier reading is returned
  int renderingsRead = 0;         ///< renderings of the line Tesseract read for this frame (0 when unchanged)
  double confidence = 0;          ///< Tesseract's mean word confidence, 0..100 (the least of the agreeing renderings)
  double minSymbolConfidence = 0; ///< the least confident character, 0..100 (of the agreeing renderings)
  /// Why the value is not valid: "absent" (no text in the region), "unparsed", "no_unit",
  /// "out_of_range", "disagreement" (no two renderings agree, or two differ), "low_confidence",
  /// "dropped_point", "digit_shape", "dropped_glyph" (the ink contradicted every rendering that
  /// read a value: Monitor/TextInkCheck.h); and "held_last_good" with a held value.
  std::vector<std::string> flags;
};

struct MonitorReading {
  std::vector<FieldReading> fields;
  /// The SID (mm) and angles (degrees, LAO > 0, CRA > 0): valid or held, absent when neither.
  std::optional<double> sidMm, primaryDeg, secondaryDeg, zoomMm;
  /// Every field's flags as "<field>:<flag>".
  std::vector<std::string> flags;
  const FieldReading* field(const std::string& name) const;
  /// True when SID and both angles were read validly from this frame.
  bool geometryValid() const;
};

struct OverlayReaderOptions {
  std::string tessdataDir;      ///< empty: defaultTessdataDir()
  std::string language = "eng"; ///< Tesseract language(s), e.g. "eng" or "eng+deu"
  double minConfidence =
      0; ///< mean word confidence below this: "low_confidence" (Tesseract's word mean is erratic; the agreement of renderings decides)
  /// A rendering with a digit (SID, zoom; digits and the direction label for angles) below
  /// this does not count as agreeing. Units and the SID label do not count: a misread unit
  /// gives a value out of range, and the label carries no value.
  double minSymbolConfidence = 30;
  /// A rendering whose digitAmbiguity reaches this does not count as agreeing: a digit that
  /// could as well be another ("47" for "4.3" under blur) is misread alike in every rendering.
  double maxDigitAmbiguity = 0.5;
};

/// $TESSDATA_PREFIX when set, else Debian's /usr/share/tesseract-ocr/5/tessdata (then
/// 4.00/tessdata) when present, else "".
std::string defaultTessdataDir();

/// One character Tesseract read, with its box in the rendering's pixels.
struct SymbolRead {
  std::string text;      ///< UTF-8
  double confidence = 0; ///< 0..100
  cv::Rect box;          ///< px of the rendering Tesseract was shown
};

/// What Tesseract returned for one rendering of a line.
struct LineText {
  std::string text;               ///< trimmed
  double confidence = 0;          ///< mean word confidence, 0..100
  double minSymbolConfidence = 0; ///< the least confident character, 0..100
  double minDigitConfidence = 0;  ///< the least confident of the digits, '.', '+', '-' (100 when none)
  double minLetterConfidence = 0; ///< the least confident of the letters (100 when none)
  /// The strongest rival of a digit or decimal point read: another digit or a point that
  /// Tesseract's LSTM also saw there, its confidence over the chosen one's (0 none, 1 a tie).
  double digitAmbiguity = 0;
  std::vector<SymbolRead> symbols; ///< in reading order
  /// False when the rendering's ink shows a decimal point or comma where the text has none
  /// (Monitor/TextInkCheck.h): the recogniser dropped or moved it, and the number is wrong.
  bool pointMarksRead = true;
  /// False when a 6 or 9 read lacks that digit's opening in the ink (Monitor/TextInkCheck.h):
  /// a dotted or slashed zero, or an 8, read as it.
  bool digitShapesAgree = true;
  /// False when a tall glyph of the ink lies under no letter or digit of the text: the
  /// recogniser left it out (Monitor/TextInkCheck.h).
  bool everyGlyphRead = true;
};

/// One line of text read from a grey region: the building block of read() and of the
/// layout search (Monitor/LayoutDiscovery.h).
struct LineRead {
  bool absent = false;                            ///< no text-like contrast in the region
  std::string text;                               ///< the first rendering's text, trimmed
  double confidence = 0, minSymbolConfidence = 0; ///< the first rendering's
  std::vector<LineText> readings;                 ///< every rendering read, in order (the first included)
  cv::Rect inkBox;                                ///< the text's bounding box inside the region, px
};
class OverlayReader {
public:
  /// Starts Tesseract (about 0.1 s). A missing tessdata folder or language file is an
  /// InputError naming it. Limits OpenMP to one thread first (Docs/Monitor.md).
  explicit OverlayReader(const OverlayReaderOptions& options = {});
  ~OverlayReader();
  OverlayReader(const OverlayReader&) = delete;
  OverlayReader& operator=(const OverlayReader&) = delete;

  /// Read every field of `layout` in an 8/16-bit grey or BGR frame. A layout problem or a
  /// region outside the frame is an InputError naming the field; a failed read is flagged.
  MonitorReading read(const cv::Mat& frame, const MonitorLayout& layout);

  /// Read one line from a grey CV_8U region (any polarity) with a character whitelist ("" none),
  /// in `renderings` (1..5) renderings of it (read() reads the SID, angles and zoom in up to
  /// five and accepts a value only when two of them agree and none differs).
  LineRead readLine(const cv::Mat& greyRegion, const std::string& whitelist, int renderings = 1);

  /// Forget the cached regions and the last good values (a new C-arm, a new session).
  void reset();

  /// How many regions were passed to Tesseract since construction (a benchmark's and a
  /// test's view of the unchanged-region cache).
  long recognitions() const;

  const OverlayReaderOptions& options() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace mtfn

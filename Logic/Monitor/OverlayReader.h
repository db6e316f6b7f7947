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
  cv::Rect region;         ///< px of the frame
  std::string rawText;     ///< what Tesseract returned, trimmed ("" when nothing)
  /// mm (SID, zoom) or degrees (LAO > 0, CRA > 0). Present when valid, or when held (the
  /// last good value, this read having failed).
  std::optional<double> value;
  bool valid = false;      ///< the value was read from this frame's text and is plausible
  bool held = false;       ///< the value is the last good one; this frame's read failed
  bool reread = true;      ///< false: the region's pixels were unchanged, the earlier reading is returned
  double confidence = 0;   ///< Tesseract's mean word confidence, 0..100
  double minSymbolConfidence = 0; ///< the least confident character, 0..100
  /// Why the value is not valid: "absent" (no text in the region), "unparsed", "no_unit",
  /// "out_of_range", "disagreement" (the two readings differ), "low_confidence"; and
  /// "held_last_good" with a held value.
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
  std::string tessdataDir;        ///< empty: defaultTessdataDir()
  std::string language = "eng";   ///< Tesseract language(s), e.g. "eng" or "eng+deu"
  double minConfidence = 0;       ///< mean word confidence below this: "low_confidence" (Tesseract's word mean is erratic; the agreement of two readings decides)
  double minSymbolConfidence = 30; ///< any character below this (in either reading): "low_confidence"
};

/// $TESSDATA_PREFIX when set, else Debian's /usr/share/tesseract-ocr/5/tessdata (then
/// 4.00/tessdata) when present, else "".
std::string defaultTessdataDir();

/// One line of text read from a grey region: the building block of read() and of the
/// layout search (Monitor/LayoutDiscovery.h).
struct LineRead {
  bool absent = false;           ///< no text-like contrast in the region
  std::string text;              ///< trimmed
  double confidence = 0, minSymbolConfidence = 0;
  /// The second opinion: the line binarised and read at a smaller scale ("" when not asked).
  std::string secondText;
  double secondConfidence = 0, secondMinSymbolConfidence = 0;
  cv::Rect inkBox;               ///< the text's bounding box inside the region, px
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

  /// Read one line from a grey CV_8U region (any polarity) with a character whitelist ("" none);
  /// with `secondOpinion` also a second rendering of it (read() asks for one for the SID,
  /// angles and zoom and accepts a value only when both readings agree).
  LineRead readLine(const cv::Mat& greyRegion, const std::string& whitelist, bool secondOpinion = false);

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

#pragma once
// The monitor layout: where a C-arm's monitor shows its overlay text, as plain values.
// Regions are fractions of the frame's width and height, so one layout serves a grabbed
// frame at any resolution (a scaled screenshot included). Reading and writing the JSON
// file is in IO/MonitorLayoutIO.h; the format is documented in Docs/Monitor.md.
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// A rectangle as fractions of the frame: x, y of the top-left corner over W, H; width,
/// height over W, H. A region inside the frame has x, y >= 0 and x + width, y + height <= 1.
struct NormalizedRect {
  double x = 0, y = 0, width = 0, height = 0;
};

/// What a field shows, which decides how its text is parsed (Monitor/FieldParsing.h).
enum class MonitorFieldKind {
  Sid,       ///< source-image distance; value in mm (the text in cm or mm)
  Primary,   ///< LAO/RAO angle; value in degrees, LAO > 0
  Secondary, ///< CRA/CAU angle; value in degrees, CRA > 0
  Zoom,      ///< field size / zoom; value in mm (the text in cm, mm or inch)
  Extra      ///< any other text (kV, mA, dose, clock): the raw text only, unless a pattern yields a number
};

const char* monitorFieldKindName(MonitorFieldKind kind); ///< "sid", "primary", ...
std::optional<MonitorFieldKind> monitorFieldKindFromName(const std::string& name);

struct MonitorField {
  std::string name; ///< unique in the layout; "sid", "primary", "secondary", "zoom", or free
  MonitorFieldKind kind = MonitorFieldKind::Extra;
  NormalizedRect region; ///< where the whole line (label and value) is shown
  /// ECMAScript regular expression the whole read line must match (upper case, runs of
  /// spaces as one); empty: the kind's default (Monitor/FieldParsing.h). Its first capture
  /// group that holds a number is the value; a group holding a direction label (LAO, RAO,
  /// CRA, CAU, KRA, KAU, ...) sets the sign, one holding a unit (CM, MM, IN) the unit.
  std::string pattern;
  /// The unit shown when the text carries none: "cm" | "mm" | "in" (SID, zoom), "deg" (angles),
  /// free for extra fields. A unit in the text wins.
  std::string unit;
  /// Plausible range of the value in the output unit (mm, degrees); absent: the kind's default.
  std::optional<double> min, max;
  /// Characters Tesseract may return for this field; empty: the kind's default.
  std::string whitelist;
};

struct MonitorLayout {
  std::string name;
  /// A configured fluoroscopic region; absent: found in each frame (Monitor/MonitorCrop.h).
  std::optional<NormalizedRect> fluoroRegion;
  std::vector<MonitorField> fields;

  const MonitorField* field(const std::string& fieldName) const;
};

/// What is wrong with the layout itself ("" when nothing): empty or duplicate names, a
/// region with non-finite or non-positive size or outside [0, 1], an invalid pattern, an
/// unknown unit, min >= max. Names the field.
std::string monitorLayoutProblem(const MonitorLayout& layout);

/// The region in pixels of a frame of `frameSize`: rounded outward, never empty. A region
/// that reaches outside the frame by more than a rounding pixel is an InputError naming the field.
cv::Rect pixelRegion(const NormalizedRect& region, cv::Size frameSize, const std::string& what);

/// The normalized rectangle of a pixel rectangle in a frame of `frameSize`.
NormalizedRect normalizedRegion(const cv::Rect& px, cv::Size frameSize);

} // namespace mtfn

#pragma once
// The text of one overlay field into a value: SID in cm or mm, LAO/RAO and CRA/CAU (English
// and German labels) or signed angles, zoom / field size. Plain strings in, plain values out;
// the OCR is in Monitor/OverlayReader.h.
#include "Monitor/MonitorLayout.h"

#include <optional>
#include <string>
#include <utility>

namespace mtfn {

/// Upper-case ASCII, ',' as '.', the degree sign dropped, runs of white space as one
/// space, trimmed: the form the patterns are matched against.
std::string normalizeOverlayText(const std::string& text);

/// The pattern a field of `kind` uses when its layout gives none (ECMAScript, matched
/// against normalizeOverlayText's output). Angles need their label (LAO 30, 30 RAO, CRA 5,
/// KAU 12) or an explicit sign (+30, -12, 0): a bare number could be either direction.
std::string defaultFieldPattern(MonitorFieldKind kind);
/// Characters Tesseract may return for a field of `kind` (empty: no restriction).
std::string defaultFieldWhitelist(MonitorFieldKind kind);
/// Plausible range in mm (SID, zoom) or degrees (angles).
std::pair<double, double> defaultFieldRange(MonitorFieldKind kind);

struct ParsedField {
  std::optional<double> value; ///< mm (SID, zoom) or degrees, LAO/CRA > 0; absent when not parsed
  /// "" when parsed and plausible; otherwise "unparsed" (the text does not match the pattern),
  /// "no_unit" (no unit in the text nor in the layout) or "out_of_range".
  std::string flag;
  std::string problem; ///< a sentence for people, "" when parsed
  /// The captured number, direction label and unit as read ("" when none), normalised.
  std::string numberText, labelText, unitText;
};

/// Whether `text` (another reading of the same line) confirms `parsed`: it parses to the same
/// value, or its normalised form holds the same number as a whole token together with the
/// same direction label and unit (its other letters misread, which the first reading checked).
bool confirmsReading(const MonitorField& field, const ParsedField& parsed, const std::string& text);

/// Parse one field's text. Extra fields without a pattern never yield a value.
ParsedField parseFieldText(const MonitorField& field, const std::string& text);

} // namespace mtfn

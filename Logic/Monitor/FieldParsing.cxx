#include "Monitor/FieldParsing.h"

#include <cctype>
#include <cmath>
#include <regex>
#include <sstream>

namespace mtfn {
namespace {

const char* const kNumber = "([0-9]{1,4}(?:\\.[0-9]{1,2})?)";
const char* const kSigned = "([+-][0-9]{1,3}(?:\\.[0-9]{1,2})?|0(?:\\.0{1,2})?)";

bool isNumber(const std::string& s) {
  if (s.empty()) return false;
  size_t i = (s[0] == '+' || s[0] == '-') ? 1 : 0;
  bool digit = false;
  for (; i < s.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(s[i]))) digit = true;
    else if (s[i] != '.') return false;
  }
  return digit;
}

/// +1 for labels that mean a positive angle (LAO, CRA), -1 for the opposite, 0 otherwise.
int directionSign(const std::string& s) {
  for (const char* p : {"LAO", "CRA", "CRAN", "KRA", "KRAN"})
    if (s == p) return +1;
  for (const char* n : {"RAO", "CAU", "CAUD", "KAU", "KAUD"})
    if (s == n) return -1;
  return 0;
}

/// mm per unit, 0 when not a length unit.
double unitScale(const std::string& s) {
  if (s == "MM" || s == "mm" || s == "M") return 1.0; // "M": "MM" with its second letter lost
  if (s == "CM" || s == "cm" || s == "C") return 10.0;
  if (s == "IN" || s == "in" || s == "\"") return 25.4;
  return 0.0;
}

} // namespace

std::string normalizeOverlayText(const std::string& text) {
  std::string out;
  bool space = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) == 0xB0) { // "°"
      ++i;
      continue;
    }
    if (std::isspace(c)) {
      space = !out.empty();
      continue;
    }
    if (space) out.push_back(' ');
    space = false;
    out.push_back(c == ',' ? '.' : static_cast<char>(std::toupper(c)));
  }
  return out;
}

std::string defaultFieldPattern(MonitorFieldKind kind) {
  const std::string n = kNumber, s = kSigned;
  switch (kind) {
    case MonitorFieldKind::Sid:
      // The label's letters are not needed for the value: I/1 and D/0 confusions in it are
      // taken ("S1D", "S10"), and a unit cut to its first letter ("C", "M") still tells cm from mm
      // (and a wrong unit gives a value out of the SID's range).
      // Any other short label ("SD", "SS" for a misread "SID") only before a space or colon:
      // the field's region says what it shows, and glued to the digits it could swallow one.
      return "(?:(?:SID|S1D|SI0|S10|5ID|FDA|FFA)(?: ?[:=])? ?|[A-Z5][A-Z0-9]{0,3}(?: ?[:=] ?| ))" + n +
             " ?(CM|MM|C|M)?";
    case MonitorFieldKind::Primary:
      return "(LAO|RAO)(?: ?:)? ?" + n + "|" + n + " ?(LAO|RAO)|(?:PRIM(?:ARY|AER)?|ROT|P)?(?: ?:)? ?" + s;
    case MonitorFieldKind::Secondary:
      return "(CRAN|CRA|CAUD|CAU|KRAN|KRA|KAUD|KAU)(?: ?:)? ?" + n + "|" + n +
             " ?(CRAN|CRA|CAUD|CAU|KRAN|KRA|KAUD|KAU)|(?:SEC(?:ONDARY)?|SEK(?:UNDAER)?|ANG|S)?(?: ?:)? ?" + s;
    case MonitorFieldKind::Zoom: return "(?:ZOOM|FD|FOV|FIELD|FELD|FORMAT)(?: ?:)? ?" + n + " ?(CM|MM|IN|C|M)?";
    case MonitorFieldKind::Extra: return "";
  }
  return "";
}

std::string defaultFieldWhitelist(MonitorFieldKind kind) {
  const std::string digits = "0123456789.,:+- ";
  switch (kind) {
    case MonitorFieldKind::Sid: return digits + "SIDFAcmCM";
    // Upper case only but for "cm": lower-case letters are where Tesseract puts misreadings
    // ("crr" for "cm" when 'r' is allowed).
    case MonitorFieldKind::Primary: return digits + "LAORPIMY\xC2\xB0";
    // No S: it reads "CRA 5" as "CRAS". Layouts with SEC/SEK labels give their own whitelist.
    case MonitorFieldKind::Secondary: return digits + "CRAUDNK\xC2\xB0";
    case MonitorFieldKind::Zoom: return digits + "ZOMFDVIELRATcmCMN\"";
    case MonitorFieldKind::Extra: return "";
  }
  return "";
}

std::pair<double, double> defaultFieldRange(MonitorFieldKind kind) {
  switch (kind) {
    case MonitorFieldKind::Sid: return {500, 1600};
    case MonitorFieldKind::Primary: return {-185, 185};
    case MonitorFieldKind::Secondary: return {-95, 95};
    case MonitorFieldKind::Zoom: return {40, 600};
    case MonitorFieldKind::Extra: return {-1e300, 1e300};
  }
  return {-1e300, 1e300};
}

ParsedField parseFieldText(const MonitorField& field, const std::string& text) {
  ParsedField r;
  std::string t = normalizeOverlayText(text);
  // Trailing punctuation is noise Tesseract adds after the last glyph ("LAO 46.", "RAO 95,").
  while (!t.empty() && std::string(".:;'`").find(t.back()) != std::string::npos) t.pop_back();
  while (!t.empty() && t.back() == ' ') t.pop_back();
  const std::string pattern = field.pattern.empty() ? defaultFieldPattern(field.kind) : field.pattern;
  if (pattern.empty()) return r; // an extra field without a pattern: text only
  std::smatch m;
  const std::regex re(pattern, std::regex::ECMAScript);
  if (t.empty() || !std::regex_match(t, m, re)) {
    r.flag = "unparsed";
    r.problem = t.empty() ? "no text read" : "\"" + t + "\" does not match the field's pattern";
    return r;
  }
  std::string number, unit;
  int sign = 0;
  // A monitor never prints a leading zero before another digit ("04.4", "06"): such a
  // number is a misread (a "9" or "1" read as "0").
  for (size_t g = 1; g < m.size(); ++g) {
    if (!m[g].matched) continue;
    const std::string s = m[g].str();
    if (number.empty() && isNumber(s)) number = s;
    else if (directionSign(s) != 0) {
      sign = directionSign(s);
      r.labelText = s;
    } else if (unitScale(s) != 0) unit = s;
  }
  r.numberText = number;
  r.unitText = unit;
  {
    const size_t d = number.find_first_of("0123456789");
    if (d != std::string::npos && number[d] == '0' && d + 1 < number.size() &&
        std::isdigit(static_cast<unsigned char>(number[d + 1]))) {
      r.flag = "unparsed";
      r.problem = "\"" + t + "\" has a number with a leading zero, which a monitor does not show";
      return r;
    }
  }
  if (number.empty()) {
    if (field.kind == MonitorFieldKind::Extra) return r;
    r.flag = "unparsed";
    r.problem = "\"" + t + "\" matches the pattern but no capture group holds a number";
    return r;
  }
  double v = std::stod(number);
  if (sign != 0) {
    if (number[0] == '+' || number[0] == '-') { // "LAO -5": a label and a sign contradict
      r.flag = "unparsed";
      r.problem = "\"" + t + "\" has both a direction label and a sign";
      return r;
    }
    v *= sign;
  }
  if (field.kind == MonitorFieldKind::Sid || field.kind == MonitorFieldKind::Zoom) {
    double scale = unitScale(unit);
    if (scale == 0) scale = unitScale(field.unit);
    if (scale == 0) {
      r.flag = "no_unit";
      r.problem = "\"" + t + "\" shows no unit and the layout gives none";
      return r;
    }
    v *= scale;
  }
  const auto range = defaultFieldRange(field.kind);
  const double lo = field.min.value_or(range.first), hi = field.max.value_or(range.second);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream s;
    s << "\"" << t << "\" gives " << v << ", outside the plausible range [" << lo << ", " << hi << "]";
    r.flag = "out_of_range";
    r.problem = s.str();
    return r;
  }
  r.value = v;
  return r;
}

namespace {

bool hasToken(const std::string& text, const std::string& token, bool numeric) {
  if (token.empty()) return true;
  for (size_t at = text.find(token); at != std::string::npos; at = text.find(token, at + 1)) {
    const auto part = [numeric](char c) {
      return numeric ? (std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-')
                     : std::isalpha(static_cast<unsigned char>(c)) != 0;
    };
    const bool before = at > 0 && part(text[at - 1]);
    const bool after = at + token.size() < text.size() && part(text[at + token.size()]);
    if (!before && !after) return true;
  }
  return false;
}

} // namespace

bool confirmsReading(const MonitorField& field, const ParsedField& parsed, const std::string& text) {
  if (!parsed.value) return false;
  const ParsedField other = parseFieldText(field, text);
  if (other.value) return *other.value == *parsed.value;
  const std::string t = normalizeOverlayText(text);
  return hasToken(t, parsed.numberText, true) && hasToken(t, parsed.labelText, false) &&
         hasToken(t, parsed.unitText, false);
}

} // namespace mtfn

#include "Monitor/MonitorLayout.h"

#include "Core/Error.h"

#include <cctype>
#include <cmath>
#include <regex>
#include <set>

namespace mtfn {

const char* monitorFieldKindName(MonitorFieldKind kind) {
  switch (kind) {
    case MonitorFieldKind::Sid: return "sid";
    case MonitorFieldKind::Primary: return "primary";
    case MonitorFieldKind::Secondary: return "secondary";
    case MonitorFieldKind::Zoom: return "zoom";
    case MonitorFieldKind::Extra: return "extra";
  }
  return "extra";
}

std::optional<MonitorFieldKind> monitorFieldKindFromName(const std::string& name) {
  for (MonitorFieldKind k : {MonitorFieldKind::Sid, MonitorFieldKind::Primary, MonitorFieldKind::Secondary,
                             MonitorFieldKind::Zoom, MonitorFieldKind::Extra})
    if (name == monitorFieldKindName(k)) return k;
  return std::nullopt;
}

const MonitorField* MonitorLayout::field(const std::string& fieldName) const {
  for (const MonitorField& f : fields)
    if (f.name == fieldName) return &f;
  return nullptr;
}

namespace {

std::string rectProblem(const NormalizedRect& r) {
  for (double v : {r.x, r.y, r.width, r.height})
    if (!std::isfinite(v)) return "has a non-finite coordinate";
  if (r.width <= 0 || r.height <= 0) return "has a width or height <= 0";
  const double eps = 1e-9;
  if (r.x < -eps || r.y < -eps || r.x + r.width > 1 + eps || r.y + r.height > 1 + eps)
    return "reaches outside the frame (fractions of width and height must lie in [0, 1])";
  return "";
}

/// What std::regex must not be given: libstdc++'s compiler multiplies a repetition count
/// by 10 per digit in a signed long without a check (undefined behaviour beyond 19 digits:
/// the fuzzer found "{2,1234888...}"), and recurses per nesting level. A field's pattern is a
/// short line: at most 256 characters, counts of at most 4 digits.
std::string patternLimitProblem(const std::string& pattern) {
  if (pattern.size() > 256) return "is longer than 256 characters";
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == '\\') {
      ++i; // an escaped character, '\{' included
      continue;
    }
    if (pattern[i] != '{') continue;
    size_t digits = 0;
    for (size_t j = i + 1;
         j < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[j])) || pattern[j] == ','); ++j) {
      digits = pattern[j] == ',' ? 0 : digits + 1;
      if (digits > 4) return "has a repetition count beyond 9999";
    }
  }
  return "";
}

} // namespace

std::string monitorLayoutProblem(const MonitorLayout& layout) {
  if (layout.fluoroRegion) {
    const std::string p = rectProblem(*layout.fluoroRegion);
    if (!p.empty()) return "fluoro_region " + p;
  }
  std::set<std::string> names;
  for (size_t i = 0; i < layout.fields.size(); ++i) {
    const MonitorField& f = layout.fields[i];
    const std::string at = "fields[" + std::to_string(i) + "]" + (f.name.empty() ? "" : " ('" + f.name + "')");
    if (f.name.empty()) return at + " has an empty name";
    if (!names.insert(f.name).second) return at + ": the name appears twice";
    const std::string p = rectProblem(f.region);
    if (!p.empty()) return at + ".region " + p;
    if (!f.pattern.empty()) {
      const std::string r = patternLimitProblem(f.pattern);
      if (!r.empty()) return at + ".pattern " + r;
      try {
        std::regex re(f.pattern, std::regex::ECMAScript);
        if (re.mark_count() < 1 && f.kind != MonitorFieldKind::Extra)
          return at + ".pattern needs a capture group holding the number";
      } catch (const std::regex_error& e) {
        return at + ".pattern is not a valid regular expression (" + e.what() + ")";
      }
    }
    switch (f.kind) {
      case MonitorFieldKind::Sid:
      case MonitorFieldKind::Zoom:
        if (!f.unit.empty() && f.unit != "cm" && f.unit != "mm" && f.unit != "in")
          return at + ".unit must be \"cm\", \"mm\" or \"in\"";
        break;
      case MonitorFieldKind::Primary:
      case MonitorFieldKind::Secondary:
        if (!f.unit.empty() && f.unit != "deg") return at + ".unit must be \"deg\"";
        break;
      case MonitorFieldKind::Extra: break;
    }
    if (f.min && !std::isfinite(*f.min)) return at + ".min is not finite";
    if (f.max && !std::isfinite(*f.max)) return at + ".max is not finite";
    if (f.min && f.max && *f.min >= *f.max) return at + ": min must be below max";
  }
  return "";
}

cv::Rect pixelRegion(const NormalizedRect& r, cv::Size frame, const std::string& what) {
  if (frame.width <= 0 || frame.height <= 0) throw InputError(what + ": the frame is empty");
  const std::string p = rectProblem(r);
  if (!p.empty()) throw InputError(what + " " + p);
  const int x0 = std::max(0, static_cast<int>(std::floor(r.x * frame.width + 1e-6)));
  const int y0 = std::max(0, static_cast<int>(std::floor(r.y * frame.height + 1e-6)));
  const int x1 = std::min(frame.width, static_cast<int>(std::ceil((r.x + r.width) * frame.width - 1e-6)));
  const int y1 = std::min(frame.height, static_cast<int>(std::ceil((r.y + r.height) * frame.height - 1e-6)));
  return {x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)};
}

NormalizedRect normalizedRegion(const cv::Rect& px, cv::Size frame) {
  return {double(px.x) / frame.width, double(px.y) / frame.height, double(px.width) / frame.width,
          double(px.height) / frame.height};
}

} // namespace mtfn

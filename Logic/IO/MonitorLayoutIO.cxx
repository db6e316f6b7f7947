#include "IO/MonitorLayoutIO.h"

#include "Core/Error.h"
#include "IO/JsonFields.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

namespace mtfn {

using nlohmann::json;
using namespace jsonfields;

namespace {

const char* const kFormat = "mtfn-monitor-layout/1";

NormalizedRect readRect(const json& v, const std::string& name, const std::string& path) {
  if (!v.is_array() || v.size() != 4)
    fail(path, "field '" + name + "' must be [x, y, width, height] as fractions of the frame's width and height");
  NormalizedRect r{number(v[0], name + "[0]", path), number(v[1], name + "[1]", path), number(v[2], name + "[2]", path),
                   number(v[3], name + "[3]", path)};
  return r;
}

json rectJson(const NormalizedRect& r) { return json::array({r.x, r.y, r.width, r.height}); }

} // namespace

MonitorLayout readMonitorLayout(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readMonitorLayout(in, path);
}

MonitorLayout readMonitorLayout(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  if (!j.is_object()) fail(path, "expected a JSON object");
  if (j.contains("format")) {
    const std::string f = text(j["format"], "format", path);
    if (f.rfind("mtfn-monitor-layout/", 0) != 0) fail(path, "field 'format' is \"" + f + "\", not a monitor layout");
    if (f != kFormat) fail(path, "field 'format': version \"" + f + "\" is not supported (expected " + kFormat + ")");
  }
  MonitorLayout l;
  if (j.contains("name")) l.name = text(j["name"], "name", path);
  if (j.contains("fluoro_region")) l.fluoroRegion = readRect(j["fluoro_region"], "fluoro_region", path);
  const json& fields = field(j, "fields", path);
  if (!fields.is_array() || fields.empty()) fail(path, "field 'fields' must be a non-empty array");
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::string at = "fields[" + std::to_string(i) + "]";
    const json& fj = fields[i];
    MonitorField f;
    f.name = text(field(fj, "name", path), at + ".name", path);
    if (fj.contains("kind")) {
      const std::string k = text(fj["kind"], at + ".kind", path);
      const auto kind = monitorFieldKindFromName(k);
      if (!kind)
        fail(path, "field '" + at + ".kind' must be sid, primary, secondary, zoom or extra (got \"" + k + "\")");
      f.kind = *kind;
    } else {
      f.kind = monitorFieldKindFromName(f.name).value_or(MonitorFieldKind::Extra);
    }
    f.region = readRect(field(fj, "region", path), at + ".region", path);
    if (fj.contains("pattern")) f.pattern = text(fj["pattern"], at + ".pattern", path);
    if (fj.contains("unit")) f.unit = text(fj["unit"], at + ".unit", path);
    if (fj.contains("whitelist")) f.whitelist = text(fj["whitelist"], at + ".whitelist", path);
    if (fj.contains("range")) {
      const json& r = fj["range"];
      if (!r.is_array() || r.size() != 2) fail(path, "field '" + at + ".range' must be [min, max]");
      f.min = number(r[0], at + ".range[0]", path);
      f.max = number(r[1], at + ".range[1]", path);
    }
    l.fields.push_back(f);
  }
  const std::string problem = monitorLayoutProblem(l);
  if (!problem.empty()) fail(path, problem);
  return l;
}

void writeMonitorLayout(const MonitorLayout& l, const std::string& path) {
  const std::string problem = monitorLayoutProblem(l);
  if (!problem.empty()) throw InputError(path + ": the layout to write is invalid: " + problem);
  json j = {{"format", kFormat}};
  if (!l.name.empty()) j["name"] = l.name;
  if (l.fluoroRegion) j["fluoro_region"] = rectJson(*l.fluoroRegion);
  json fields = json::array();
  for (const MonitorField& f : l.fields) {
    json fj = {{"name", f.name}, {"kind", monitorFieldKindName(f.kind)}, {"region", rectJson(f.region)}};
    if (!f.unit.empty()) fj["unit"] = f.unit;
    if (!f.pattern.empty()) fj["pattern"] = f.pattern;
    if (!f.whitelist.empty()) fj["whitelist"] = f.whitelist;
    if (f.min || f.max) fj["range"] = {f.min.value_or(-1e300), f.max.value_or(1e300)};
    fields.push_back(fj);
  }
  j["fields"] = fields;
  writeJsonFile(j, path);
}

cv::Mat readMonitorFrame(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path + ": cannot open the file (missing or unreadable)");
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path + ": not an image OpenCV can read (PNG, JPEG, TIFF, BMP)");
  if (m.dims != 2) throw InputError(path + ": not a 2D image");
  if (m.depth() != CV_8U && m.depth() != CV_16U) throw InputError(path + ": only 8- and 16-bit frames are supported");
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  else if (m.channels() == 2) throw InputError(path + ": grey-with-alpha frames are not supported");
  return m;
}

} // namespace mtfn

#include "IO/CalibrationFiles.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/JsonFields.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>

namespace mtfn {

using nlohmann::json;
using namespace jsonfields;

namespace {

void checkFormat(const json& j, const std::string& expected, const std::string& file) {
  const json& f = field(j, "format", file);
  if (!f.is_string() || f.get<std::string>() != expected)
    fail(file, "field 'format' must be \"" + expected + "\" (got " + f.dump() + ")");
}

/// A number, or null for "not available" (written for NaN).
double numberOrNaN(const json& v, const std::string& name, const std::string& file, bool nullable = false) {
  if (nullable && v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) fail(file, "field '" + name + "' must be a number");
  return v.get<double>();
}

int integer(const json& v, const std::string& name, const std::string& file) {
  if (!isInt(v) || v.get<long>() < 0) fail(file, "field '" + name + "' must be a non-negative integer");
  return v.get<int>();
}

json numberOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

std::map<std::string, std::string> inputsFrom(const json& j, const std::string& file) {
  std::map<std::string, std::string> m;
  if (!j.contains("inputs")) return m;
  const json& in = j["inputs"];
  if (!in.is_object()) fail(file, "field 'inputs' must be an object of role: path");
  for (auto it = in.begin(); it != in.end(); ++it) m[it.key()] = text(it.value(), "inputs." + it.key(), file);
  return m;
}

} // namespace

std::string utcNowIso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void writeTrackerCalibration(const TrackerCalibrationRecord& r, const std::string& path) {
  json j{{"format", "mtfn-calibration/1"}};
  j["TrackerToFG"] = toJson(r.trackerToFG);
  j["date"] = r.date;
  j["inputs"] = r.inputs;
  j["FRE_mm"] = numberOrNull(r.freMm);
  j["TRE_LOO_mm"] = numberOrNull(r.treLooMm);
  j["n_points"] = r.points.size();
  j["scale"] = numberOrNull(r.scale);
  j["flags"] = r.flags;
  json pts = json::array();
  for (const auto& p : r.points)
    pts.push_back({{"id", p.id},
                   {"tracker_mm", toJson(p.trackerMm)},
                   {"fg_mm", toJson(p.fgMm)},
                   {"residual_mm", numberOrNull(p.residualMm)},
                   {"tre_loo_mm", numberOrNull(p.treLooMm)}});
  j["points"] = pts;
  writeTextAtomically(path, j.dump(2) + "\n");
}

TrackerCalibrationRecord readTrackerCalibration(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readTrackerCalibration(in, path);
}

TrackerCalibrationRecord readTrackerCalibration(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  checkFormat(j, "mtfn-calibration/1", path);
  TrackerCalibrationRecord r;
  r.trackerToFG = rigid(field(j, "TrackerToFG", path), "TrackerToFG", path);
  r.date = text(field(j, "date", path), "date", path);
  r.inputs = inputsFrom(j, path);
  r.freMm = numberOrNaN(field(j, "FRE_mm", path), "FRE_mm", path);
  r.treLooMm = numberOrNaN(field(j, "TRE_LOO_mm", path), "TRE_LOO_mm", path, true);
  const int n = integer(field(j, "n_points", path), "n_points", path);
  if (j.contains("scale")) r.scale = numberOrNaN(j["scale"], "scale", path, true);
  if (j.contains("flags")) {
    if (!j["flags"].is_array()) fail(path, "field 'flags' must be an array of strings");
    for (const json& f : j["flags"]) r.flags.push_back(text(f, "flags[]", path));
  }
  const json& pts = field(j, "points", path);
  if (!pts.is_array()) fail(path, "field 'points' must be an array");
  if (static_cast<int>(pts.size()) != n)
    fail(path,
         "field 'n_points' is " + std::to_string(n) + " but 'points' has " + std::to_string(pts.size()) + " entries");
  for (size_t k = 0; k < pts.size(); ++k) {
    const std::string at = "points[" + std::to_string(k) + "].";
    const json& p = pts[k];
    TrackerCalibrationRecord::Point q;
    if (!isInt(field(p, "id", path))) fail(path, "field '" + at + "id' must be an integer");
    q.id = p["id"].get<int>();
    q.trackerMm = vec<3>(field(p, "tracker_mm", path), at + "tracker_mm", path);
    q.fgMm = vec<3>(field(p, "fg_mm", path), at + "fg_mm", path);
    q.residualMm = numberOrNaN(field(p, "residual_mm", path), at + "residual_mm", path, true);
    q.treLooMm = numberOrNaN(field(p, "tre_loo_mm", path), at + "tre_loo_mm", path, true);
    r.points.push_back(q);
  }
  return r;
}

std::string tipTransformName(const std::string& tool) {
  // Frame names never contain "To" (Docs/Conventions.md "Tracker names"), so the last "To" splits tool and frame.
  const auto to = tool.rfind("To");
  const std::string base = to == std::string::npos || to == 0 ? tool : tool.substr(0, to);
  return base + "TipTo" + base;
}

void writeToolCalibration(const ToolCalibrationRecord& r, const std::string& path) {
  json j{{"format", "mtfn-tool-calibration/1"}};
  j["name"] = r.name;
  j[r.name] = toJson(r.tipToTool);
  j["tool"] = r.tool;
  j["tip_mm"] = toJson(Vec3(r.tipToTool.topRightCorner<3, 1>()));
  j["pivot_point_tracker_mm"] = toJson(r.pivotInTrackerMm);
  j["rms_error_mm"] = r.rmsErrorMm;
  j["mean_error_mm"] = r.meanErrorMm;
  j["max_error_mm"] = r.maxErrorMm;
  j["n_poses"] = r.posesUsed;
  j["n_outliers"] = r.outliers;
  j["n_skipped_invalid"] = r.skippedInvalid;
  j["rotation_spread_deg"] = r.rotationSpreadDeg;
  j["weakest_axis_spread_deg"] = r.weakestAxisSpreadDeg;
  j["flags"] = r.flags;
  j["date"] = r.date;
  j["inputs"] = r.inputs;
  writeTextAtomically(path, j.dump(2) + "\n");
}

ToolCalibrationRecord readToolCalibration(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readToolCalibration(in, path);
}

ToolCalibrationRecord readToolCalibration(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  checkFormat(j, "mtfn-tool-calibration/1", path);
  ToolCalibrationRecord r;
  r.name = text(field(j, "name", path), "name", path);
  r.tipToTool = rigid(field(j, r.name, path), r.name, path);
  if (j.contains("tool")) r.tool = text(j["tool"], "tool", path);
  if (j.contains("pivot_point_tracker_mm"))
    r.pivotInTrackerMm = vec<3>(j["pivot_point_tracker_mm"], "pivot_point_tracker_mm", path);
  if (j.contains("rms_error_mm")) r.rmsErrorMm = numberOrNaN(j["rms_error_mm"], "rms_error_mm", path);
  if (j.contains("mean_error_mm")) r.meanErrorMm = numberOrNaN(j["mean_error_mm"], "mean_error_mm", path);
  if (j.contains("max_error_mm")) r.maxErrorMm = numberOrNaN(j["max_error_mm"], "max_error_mm", path);
  if (j.contains("n_poses")) r.posesUsed = integer(j["n_poses"], "n_poses", path);
  if (j.contains("n_outliers")) r.outliers = integer(j["n_outliers"], "n_outliers", path);
  if (j.contains("n_skipped_invalid")) r.skippedInvalid = integer(j["n_skipped_invalid"], "n_skipped_invalid", path);
  if (j.contains("rotation_spread_deg"))
    r.rotationSpreadDeg = numberOrNaN(j["rotation_spread_deg"], "rotation_spread_deg", path);
  if (j.contains("weakest_axis_spread_deg"))
    r.weakestAxisSpreadDeg = numberOrNaN(j["weakest_axis_spread_deg"], "weakest_axis_spread_deg", path);
  if (j.contains("flags")) {
    if (!j["flags"].is_array()) fail(path, "field 'flags' must be an array of strings");
    for (const json& f : j["flags"]) r.flags.push_back(text(f, "flags[]", path));
  }
  if (j.contains("date")) r.date = text(j["date"], "date", path);
  r.inputs = inputsFrom(j, path);
  return r;
}

} // namespace mtfn

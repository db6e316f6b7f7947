// mtfn calibrate-pivot: the tip offset of a tracked tool (StylusTipToStylus) from a
// recording of the tool pivoted about its tip (Docs/Calibration.md).
#include "CommandSupport.h"

#include "Calibration/PivotCalibration.h"
#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/PoseCsv.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <sstream>

namespace mtfn::cli {
namespace {

struct PivotOptions {
  std::string input, tool = "StylusToTracker", out;
  bool json = false, keepOutliers = false;
  double minSpreadDeg = 15;
  int minPoses = 10;
};

std::string vec(const Vec3& v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << v.x() << " " << v.y() << " " << v.z();
  return s.str();
}

void run(const PivotOptions& o) {
  const TrackedPoses tp = readTrackedPoses(o.input, o.tool);
  log("read " + std::to_string(tp.table.poses.size()) + " valid " + o.tool + " poses from " + o.input +
      (tp.skipped ? " (skipped " + std::to_string(tp.skipped) + " frames whose status is not OK)" : ""));
  PivotCalibrationOptions po;
  po.removeOutliers = !o.keepOutliers;
  po.minRotationSpreadDeg = o.minSpreadDeg;
  po.minPoses = o.minPoses;
  PivotCalibrationResult r;
  {
    ScopedTimer t("pivot calibration");
    r = calibratePivot(tp.table.poses, po);
  }
  ToolCalibrationRecord rec;
  rec.name = tipTransformName(o.tool);
  rec.tool = o.tool;
  rec.tipToTool = r.tipToTool;
  rec.pivotInTrackerMm = r.pivotInTracker;
  rec.rmsErrorMm = r.rmsErrorMm;
  rec.meanErrorMm = r.meanErrorMm;
  rec.maxErrorMm = r.maxErrorMm;
  rec.posesUsed = r.posesUsed;
  rec.outliers = static_cast<int>(r.outliers.size());
  rec.skippedInvalid = tp.skipped;
  rec.rotationSpreadDeg = r.rotationSpreadDeg;
  rec.weakestAxisSpreadDeg = r.weakestAxisSpreadDeg;
  rec.date = utcNowIso8601();
  rec.inputs = {{"poses", std::filesystem::absolute(o.input).string()}};
  // Plus recommends a warning when more than a few percent of the poses are outliers:
  // the result is kept but flagged (exit code 4).
  if (rec.outliers > 0.05 * tp.table.poses.size()) rec.flags.push_back("many_outliers");
  writeToolCalibration(rec, o.out);
  log("wrote " + rec.name + " to " + o.out);
  if (!r.outliers.empty())
    log("rejected " + std::to_string(r.outliers.size()) + " outlier poses (tip residual above mean + 3 SD)");

  if (o.json) {
    nlohmann::json j{{"name", rec.name},
                     {"tip_mm", {r.tipInTool.x(), r.tipInTool.y(), r.tipInTool.z()}},
                     {"pivot_point_tracker_mm", {r.pivotInTracker.x(), r.pivotInTracker.y(), r.pivotInTracker.z()}},
                     {"rms_error_mm", r.rmsErrorMm},
                     {"mean_error_mm", r.meanErrorMm},
                     {"max_error_mm", r.maxErrorMm},
                     {"n_poses", r.posesUsed},
                     {"n_outliers", rec.outliers},
                     {"n_skipped_invalid", tp.skipped},
                     {"rotation_spread_deg", r.rotationSpreadDeg},
                     {"weakest_axis_spread_deg", r.weakestAxisSpreadDeg},
                     {"flags", rec.flags},
                     {"out", o.out}};
    std::cout << j.dump() << std::endl;
  } else {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(3);
    s << rec.name << " (tip in the " << o.tool.substr(0, o.tool.rfind("To")) << " frame): " << vec(r.tipInTool)
      << " mm\n"
      << "pivot point in the tracker frame: " << vec(r.pivotInTracker) << " mm\n"
      << "RMS error: " << r.rmsErrorMm << " mm (mean " << r.meanErrorMm << ", max " << r.maxErrorMm << ") over "
      << r.posesUsed << " poses, " << rec.outliers << " outliers rejected, " << tp.skipped
      << " invalid frames skipped\n"
      << "rotation spread: " << r.rotationSpreadDeg << " deg (weakest axis " << r.weakestAxisSpreadDeg << " deg RMS)\n";
    if (!rec.flags.empty()) s << "flagged: many outliers (" << rec.outliers << " of " << tp.table.poses.size() << ")\n";
    std::cout << s.str();
  }
  if (!rec.flags.empty()) setExitCode(Flagged);
}

void addCalibratePivotCommand(CLI::App& app) {
  auto o = std::make_shared<PivotOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate-pivot",
      "Pivot calibration: the tool's tip offset (e.g. StylusTipToStylus) from a recording of the tool pivoted about "
      "its tip in a divot. Exit 3 when the recording rotates too little.");
  cmd->add_option("--input", o->input, "Recording: Plus sequence (.igs.mha, .seq.mha) or pose CSV (m00,...,m33)")
      ->required();
  cmd->add_option("--tool", o->tool, "Tracked transform that was pivoted (Plus name)")->capture_default_str();
  cmd->add_option("--out", o->out, "Output JSON (mtfn-tool-calibration/1), e.g. StylusTipToStylus.json")->required();
  cmd->add_option("--min-spread-deg", o->minSpreadDeg, "Smallest accepted rotation spread between two poses (deg)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--min-poses", o->minPoses, "Fewest valid poses accepted")
      ->capture_default_str()
      ->check(CLI::Range(3, 1000000));
  cmd->add_flag("--keep-outliers", o->keepOutliers, "Do not reject outlier poses (default: reject beyond mean + 3 SD)");
  cmd->add_flag("--json", o->json, "Print the result as one JSON line on stdout (logs stay on stderr)");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"calibrate-pivot", &addCalibratePivotCommand};
} // namespace
} // namespace mtfn::cli

// mtfn roadmap: the tracked tool drawn on a case's fluoroscopic frame (2D navigation).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "Navigation/ToolProjection.h"

#include <iostream>

namespace mtfn::cli {
namespace {

struct RoadmapOptions {
  std::string caseDir, pose, calibration, toolPose, tip, out;
  std::string tool = "NeedleToTracker";
  double shaftMm = 50;
  std::string projection = "dlt";
};

/// {"<Tool>ToTracker": 4x4} (the transform as Plus names it), validated as rigid.
Mat4 readToolPose(const std::string& path, const std::string& name) {
  return jsonfields::rigidField(jsonfields::readJsonFile(path), name, path);
}

void run(const RoadmapOptions& o) {
  const EvaluationCase c = readCase(o.caseDir);
  const RegistrationResult pose = readResult(o.pose);
  if (!pose.P && !pose.FGToSource) throw InputError(o.pose + ": has neither P nor FGToSource");
  if (o.projection == "pnp" && !pose.FGToSource) throw InputError(o.pose + ": --projection pnp needs FGToSource");
  // dlt: the image's own P (immune to a wrong SID reading, which the paper found its largest
  // error); pnp: K [R|t] from carm.json's SID and the PnP pose (6 parameters instead of 11:
  // 17-36 % less tip error on raw images at 2000 photons, Docs/Experiments-Pose.md).
  if (o.projection == "dlt" && !pose.P)
    log("note: " + o.pose + " has no P (no DLT: fewer than 6 fiducials or one layer); using its FGToSource");
  const Mat34 P = (o.projection == "pnp" || !pose.P) ? c.carm.camera().projectionMatrix(*pose.FGToSource) : *pose.P;
  const TrackerCalibrationRecord cal = readTrackerCalibration(o.calibration);
  const Mat4 toolToTracker = readToolPose(o.toolPose, o.tool);
  Vec3 tip = Vec3::Zero();
  if (!o.tip.empty()) tip = readToolCalibration(o.tip).tipToTool.topRightCorner<3, 1>();
  // The shaft point lies back along the tip's direction from the sensor origin (the
  // needle axis of a tip-calibrated needle), or along -z when the tip is at the origin.
  const Vec3 axis = tip.norm() > 1e-6 ? tip.normalized() : Vec3(0, 0, 1);
  const Vec3 shaft = tip - o.shaftMm * axis;
  const ProjectedTool t = projectTool(P, cal.trackerToFG, toolToTracker, tip, shaft);
  if (!t.inFront) throw ProcessingError("the tool lies behind the X-ray source in this view");
  const cv::Mat overlay = drawRoadmap(c.fluoroLineIntegral, t);
  writeColorImage(overlay, o.out);
  std::cout << "tip " << t.tip.x() << " " << t.tip.y() << " px, shaft " << t.shaft.x() << " " << t.shaft.y()
            << " px -> " << o.out << "\n";
}

void addRoadmapCommand(CLI::App& app) {
  auto o = std::make_shared<RoadmapOptions>();
  auto* sub = app.add_subcommand("roadmap", "Draw the tracked tool on a case's fluoroscopic frame (2D navigation)");
  sub->add_option("case", o->caseDir, "Evaluation case folder (its fluoro image)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--pose", o->pose, "result.json of `mtfn pose` (its P)")->required();
  sub->add_option("--calibration", o->calibration, "TrackerToFG.json of `mtfn calibrate-tracker`")->required();
  sub->add_option("--tool-pose", o->toolPose, "JSON with the tool's transform, e.g. {\"NeedleToTracker\": 4x4}")
      ->required();
  sub->add_option("--tool", o->tool, "Name of that transform")->capture_default_str();
  sub->add_option("--tip", o->tip, "Tip calibration (mtfn calibrate-pivot output); default: tip at the sensor origin");
  sub->add_option("--shaft-mm", o->shaftMm, "Shaft point distance behind the tip, mm")->capture_default_str();
  sub->add_option("--projection", o->projection,
                  "dlt: result.json's P (the DLT's); pnp: K [R|t] of its FGToSource with carm.json's SID")
      ->check(CLI::IsMember({"dlt", "pnp"}))
      ->capture_default_str();
  sub->add_option("-o,--out", o->out, "Overlay PNG")->required();
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"roadmap", &addRoadmapCommand};
} // namespace
} // namespace mtfn::cli

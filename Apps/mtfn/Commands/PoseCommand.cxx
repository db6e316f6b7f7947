// mtfn pose CASE: C-arm pose from the mounting frame's fiducials (detect, match, DLT, PnP).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/JsonFields.h"
#include "Pose/CArmPoseEstimator.h"

#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

struct PoseOptions {
  std::string caseDir, out, prior, report;
  bool json = false;
};

/// The view's account (Pose/MatchReport.h) as JSON: counts, each rejected blob and why, the
/// missed ids, the refusal.
nlohmann::json reportJson(const CArmPoseEstimate& est) {
  const FiducialMatchReport& r = est.report;
  nlohmann::json rejected = nlohmann::json::array();
  for (const auto& b : r.rejected) {
    const Vec2& uv = est.detections[b.detection].uv;
    nlohmann::json e = {{"uv", {uv.x(), uv.y()}}, {"why", rejectionName(b.why)}};
    if (b.nearestId >= 0) {
      e["nearest_id"] = b.nearestId;
      e["distance_px"] = b.distancePx;
      e["size_ratio"] = b.sizeRatio;
    }
    rejected.push_back(e);
  }
  nlohmann::json j = {{"detected", r.detected},
                      {"matched", r.matched},
                      {"rejected", rejected},
                      {"missed_ids", r.missedIds},
                      {"summary", r.summary()}};
  if (r.expectedInView >= 0) {
    j["expected_in_view"] = r.expectedInView;
    j["overlapping"] = r.overlapping;
  }
  if (!est.refusal.empty()) j["refusal"] = est.refusal;
  if (est.mirrored) j["mirrored"] = true;
  j["traces_removed"] = est.tracesRemoved;
  return j;
}

void run(const PoseOptions& o) {
  const EvaluationCase c = readCase(o.caseDir);
  const CArmCamera cam = c.carm.camera();
  CArmPoseOptions opts;
  if (!o.prior.empty()) {
    const RegistrationResult prior = readResult(o.prior);
    if (!prior.FGToSource) throw InputError(o.prior + ": no FGToSource to use as a prior");
    opts.priorFGToSource = *prior.FGToSource;
  }
  RegistrationResult r;
  r.method = RegistrationMethod::Pose;
  ScopedTimer timer("C-arm pose");
  const CArmPoseEstimate est = tryEstimateCArmPose(c.fluoroLineIntegral, cam, c.frame, opts);
  const std::string out = o.out.empty() ? (std::filesystem::path(o.caseDir) / "result.json").string() : o.out;
  if (!o.report.empty()) jsonfields::writeJsonFile(reportJson(est), o.report);
  if (!est.posed()) {
    // A refusal is a state with its reason, never a pose: result.json says failed (no_pose,
    // pose_refused or image_mirrored), the report says what was seen.
    r.status = RegistrationStatus::Failed;
    r.flags = {"no_pose", est.mirrored ? "image_mirrored" : "pose_refused"};
    r.seconds["total"] = timer.seconds();
    writeResult(r, out);
    if (o.json)
      std::cout << nlohmann::json{{"status", "refused"},
                                  {"flags", r.flags},
                                  {"refusal", est.refusal},
                                  {"report", reportJson(est)},
                                  {"result", out}}
                       .dump()
                << "\n";
    else std::cout << "pose: " << est.report.summary() << "\n";
    throw ProcessingError("C-arm pose refused: " + est.refusal);
  }
  r.status = est.flags.empty() ? RegistrationStatus::Ok : RegistrationStatus::Flagged;
  r.flags = est.flags;
  r.FGToSource = est.FGToSource;
  r.P = est.projection(cam);
  r.fiducialsUsed = est.fiducialIds;
  r.reprojectionRmsPx = est.dlt ? est.dlt->rmsPx : est.pnpRmsPx;
  r.seconds["total"] = timer.seconds();
  writeResult(r, out);
  for (const auto& note : est.notes) log("flag: " + note);
  if (o.json) {
    nlohmann::json uvs = nlohmann::json::array(); // detected centres of the matched fiducials, in fiducials_used order
    for (const Vec2& p : est.uv) uvs.push_back({p.x(), p.y()});
    nlohmann::json j = {{"status", statusName(r.status)},
                        {"flags", r.flags},
                        {"fiducials_detected", est.detections.size()},
                        {"fiducials_used", r.fiducialsUsed},
                        {"fiducials_uv", uvs},
                        {"pnp_rms_px", est.pnpRmsPx},
                        {"FGToSource", jsonfields::toJson(est.FGToSource)},
                        {"P", jsonfields::toJson(r.P.value())},
                        {"report", reportJson(est)},
                        {"result", out}};
    if (est.dlt) {
      j["dlt_rms_px"] = est.dlt->rmsPx;
      j["dlt_sid_mm"] = est.dltSid;
    }
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "pose: " << est.fiducialIds.size() << " of " << c.frame.fiducials.size() << " fiducials matched ("
              << est.detections.size() << " blobs), PnP RMS " << est.pnpRmsPx << " px";
    if (est.dlt) std::cout << ", DLT RMS " << est.dlt->rmsPx << " px, DLT SID " << est.dltSid << " mm";
    std::cout << "\n" << est.report.summary() << "\nstatus " << statusName(r.status) << ", written to " << out << "\n";
  }
  if (r.status == RegistrationStatus::Flagged) setExitCode(Flagged);
}

void addPoseCommand(CLI::App& app) {
  auto o = std::make_shared<PoseOptions>();
  auto* sub = app.add_subcommand("pose", "C-arm pose of a case from the frame's fiducials (writes result.json)");
  sub->add_option("case", o->caseDir, "Evaluation case folder")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--out", o->out, "result.json to write (default CASE/result.json)");
  sub->add_option("--prior", o->prior, "A result.json whose FGToSource is a rough prior (e.g. the previous frame)");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout (with the view's report)");
  sub->add_option("--report", o->report,
                  "Write the view's report as JSON: spheres expected in view, detected, matched, each rejected "
                  "blob and why (gate, size, reprojection, taken), missed ids, the refusal");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"pose", &addPoseCommand};
} // namespace
} // namespace mtfn::cli

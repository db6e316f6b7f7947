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
  std::string caseDir, out, prior;
  bool json = false;
};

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
  CArmPoseEstimate est;
  try {
    est = estimateCArmPose(c.fluoroLineIntegral, cam, c.frame, opts);
  } catch (const ProcessingError& e) {
    r.status = RegistrationStatus::Failed;
    r.flags = {"no_pose"};
    r.seconds["total"] = timer.seconds();
    writeResult(r, o.out.empty() ? o.caseDir + "/result.json" : o.out);
    throw;
  }
  r.status = est.flags.empty() ? RegistrationStatus::Ok : RegistrationStatus::Flagged;
  r.flags = est.flags;
  r.FGToSource = est.FGToSource;
  r.P = est.projection(cam);
  r.fiducialsUsed = est.fiducialIds;
  r.reprojectionRmsPx = est.dlt ? est.dlt->rmsPx : est.pnpRmsPx;
  r.seconds["total"] = timer.seconds();
  const std::string out = o.out.empty() ? (std::filesystem::path(o.caseDir) / "result.json").string() : o.out;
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
    std::cout << "\nstatus " << statusName(r.status) << ", written to " << out << "\n";
  }
  if (r.status == RegistrationStatus::Flagged) setExitCode(Flagged);
}

void addPoseCommand(CLI::App& app) {
  auto o = std::make_shared<PoseOptions>();
  auto* sub = app.add_subcommand("pose", "C-arm pose of a case from the frame's fiducials (writes result.json)");
  sub->add_option("case", o->caseDir, "Evaluation case folder")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--out", o->out, "result.json to write (default CASE/result.json)");
  sub->add_option("--prior", o->prior, "A result.json whose FGToSource is a rough prior (e.g. the previous frame)");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"pose", &addPoseCommand};
} // namespace
} // namespace mtfn::cli

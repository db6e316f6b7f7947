// mtfn register CASE --method ours|naive|pose-only: fluoroscopy-to-CT registration of a
// case (algorithms.md §12) into result.json (DESIGN.md §4).
//   ours      PnP pose of the frame (estimateCArmPose) composed with init.json's
//             PatientToFG, T_Patient^Source = T_FG^Source T_Patient^FG, then the two-level
//             intensity registration. When PnP fails: the naive start, status
//             "fallback_naive", flag "pose_failed".
//   naive     the nominal pose from carm.json's angles (AP when absent) and sod, the CT
//             centre at the isocentre, then the same intensity registration (wider search).
//   pose-only PnP pose composed with a fixed correction (--correction {"PatientToFG": 4x4}),
//             no intensity step.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "DRR/LevelVolumes.h"
#include "Geometry/CArmPose.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "JsonOutput.h"
#include "Pose/CArmPoseEstimator.h"
#include "Registration/FluoroCTRegistration.h"

#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

struct RegisterOptions {
  std::string caseDir, out, method = "ours", correction;
  bool json = false, keepFiducials = false;
  int threads = 0, population = 0;
  std::uint64_t seed = 1;
};

Mat4 nominalPatientToSource(const EvaluationCase& c, const Vec3& ctCentre, std::vector<std::string>& notes) {
  const CArmSpec::Angles a = c.carm.angles.value_or(CArmSpec::Angles{});
  if (!c.carm.angles) notes.push_back("carm.json has no angles: AP assumed");
  double sod = 0;
  if (c.carm.sod) {
    sod = *c.carm.sod;
  } else {
    sod = 0.6 * c.carm.sid;
    notes.push_back("carm.json has no sod: " + std::to_string(sod) + " mm (0.6 SID) assumed");
  }
  return invertRigid(sourceToLPSFromAngles(a.primary * M_PI / 180, a.secondary * M_PI / 180, sod, ctCentre));
}

/// Mask (CV_8UC1, 255 = used) without the frame's fiducials, drawn where the PnP pose
/// projects them (radius: the sphere's projected radius + 2 px): the aluminium spheres are
/// in the image but not in the patient CT, and their strong edges would pull the DRR.
cv::Mat fiducialMask(const FrameDefinition& frame, const CArmCamera& cam, const Mat4& FGToSource) {
  cv::Mat mask(cam.height(), cam.width(), CV_8UC1, cv::Scalar(255));
  for (const Fiducial& f : frame.fiducials) {
    const Vec3 p = transformPoint(FGToSource, f.center);
    if (!(p.z() > 0)) continue;
    const Vec2 uv = cam.project(p);
    const double r = 0.5 * f.diameter * cam.sid() / p.z() / std::min(cam.pixelSpacing().x(), cam.pixelSpacing().y()) + 2;
    cv::circle(mask, cv::Point(int(std::lround(uv.x())), int(std::lround(uv.y()))), int(std::ceil(r)), cv::Scalar(0),
               cv::FILLED);
  }
  return mask;
}

void run(const RegisterOptions& o) {
  if (o.method != "ours" && o.method != "naive" && o.method != "pose-only")
    throw CLI::ValidationError("--method", "must be ours, naive or pose-only");
  if (o.method == "pose-only" && o.correction.empty())
    throw CLI::ValidationError("--correction", "pose-only needs --correction correction.json");
  ScopedTimer total("register (" + o.method + ")");
  const EvaluationCase c = readCase(o.caseDir);
  const CArmCamera cam = c.carm.camera();
  const std::string out = o.out.empty() ? (std::filesystem::path(o.caseDir) / "result.json").string() : o.out;
  std::optional<Mat4> correction;
  if (!o.correction.empty()) correction = readInitPose(o.correction);

  RegistrationResult r;
  r.method = o.method;
  std::vector<std::string> notes;
  std::optional<Mat4> init;
  bool naive = o.method == "naive";
  if (o.method != "naive") {
    try {
      const CArmPoseEstimate est = estimateCArmPose(c.fluoroLineIntegral, cam, c.frame);
      r.FGToSource = est.FGToSource;
      r.P = est.projection(cam);
      r.fiducialsUsed = est.fiducialIds;
      r.reprojectionRmsPx = est.dlt ? est.dlt->rmsPx : est.pnpRmsPx;
      r.flags = est.flags;
      if (!est.flags.empty()) r.status = "flagged";
      for (const auto& n : est.notes) notes.push_back(n);
      init = est.FGToSource * (o.method == "pose-only" ? *correction : c.initPatientToFG);
    } catch (const ProcessingError& e) {
      if (o.method == "pose-only") {
        r.status = "failed";
        r.flags = {"pose_failed"};
        r.seconds["total"] = total.seconds();
        writeResult(r, out);
        throw;
      }
      log(std::string("C-arm pose failed, falling back to the naive start: ") + e.what());
      r.status = "fallback_naive";
      r.flags.push_back("pose_failed");
      naive = true;
    }
  }

  if (o.method == "pose-only") {
    r.PatientToSource = *init;
    r.seconds["total"] = total.seconds();
  } else {
    const VolumeF ct = readVolume(c.ctPath);
    const Vec3 centre = ct.center();
    if (naive) init = nominalPatientToSource(c, centre, notes);
    FluoroCTRegistrationOptions ro;
    ro.seed = o.seed;
    ro.threads = o.threads;
    if (naive) { // the nominal pose is far less certain than PnP + init.json
      ro.coarseSigma << 8 * M_PI / 180, 8 * M_PI / 180, 8 * M_PI / 180, 20, 20, 30;
      ro.populationSize = 20;
      ro.coarseMaxEvaluations = 3000;
    }
    if (o.population > 0) ro.populationSize = o.population;
    if (r.FGToSource && !o.keepFiducials) ro.mask = fiducialMask(c.frame, cam, *r.FGToSource);
    const double depth = transformPoint(*init, centre).z();
    const double sod = depth > 0 && depth < cam.sid() ? depth : c.carm.sod.value_or(0.6 * cam.sid());
    LevelVolumes::Options lo;
    lo.attenuation.threads = o.threads;
    const LevelVolumes volumes(ct, cam, sod, {ro.coarseLevel, ro.fineLevel}, lo);
    const FluoroCTRegistrationResult res = registerFluoroToCT(c.fluoroLineIntegral, volumes, centre, *init, ro);
    r.PatientToSource = res.patientToSource;
    r.similarityCost = res.cost;
    r.evaluations = int(res.evaluations());
    r.seconds["coarse"] = res.coarseSeconds;
    r.seconds["fine"] = res.fineSeconds;
    r.seconds["total"] = total.seconds();
    log("coarse: cost " + std::to_string(res.initialCost) + " -> " + std::to_string(res.coarseCost) + ", " +
        std::to_string(res.coarseEvaluations) + " evaluations (" + res.coarseStop + "); fine: cost " +
        std::to_string(res.cost) + ", " + std::to_string(res.fineEvaluations) + " evaluations (" + res.fineStop + ")");
  }
  for (const auto& n : notes) log("note: " + n);
  writeResult(r, out);
  if (o.json) {
    nlohmann::json j = {{"method", r.method}, {"status", r.status}, {"flags", r.flags},
                        {"PatientToSource", toJsonMatrix(*r.PatientToSource)}, {"result", out}};
    if (r.FGToSource) j["FGToSource"] = toJsonMatrix(*r.FGToSource);
    if (r.similarityCost) j["similarity_cost"] = *r.similarityCost;
    if (r.evaluations) j["evaluations"] = *r.evaluations;
    j["seconds"] = r.seconds;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "register (" << r.method << "): status " << r.status;
    if (r.similarityCost) std::cout << ", cost " << *r.similarityCost << ", " << *r.evaluations << " evaluations";
    std::cout << ", " << r.seconds["total"] << " s, written to " << out << "\n";
  }
  if (r.status != "ok") setExitCode(Flagged);
}

void addRegisterCommand(CLI::App& app) {
  auto o = std::make_shared<RegisterOptions>();
  auto* sub = app.add_subcommand("register", "Register a case's fluoroscopy image to its CT (writes result.json)");
  sub->add_option("case", o->caseDir, "Evaluation case folder")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--method", o->method, "ours | naive | pose-only")
      ->capture_default_str()
      ->check(CLI::IsMember({"ours", "naive", "pose-only"}));
  sub->add_option("-o,--out", o->out, "result.json to write (default CASE/result.json)");
  sub->add_option("--correction", o->correction, "pose-only: {\"PatientToFG\": 4x4} composed with the PnP pose")
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", o->seed, "CMA-ES seed")->capture_default_str();
  sub->add_option("--population", o->population, "CMA-ES population (0 = the method's default)");
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)");
  sub->add_flag("--keep-fiducials", o->keepFiducials,
                "Do not mask the frame's fiducials (projected with the PnP pose) out of the similarity");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"register", &addRegisterCommand};
} // namespace
} // namespace mtfn::cli

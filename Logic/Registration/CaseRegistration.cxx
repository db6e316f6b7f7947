#include "Registration/CaseRegistration.h"

#include "Case/RegistrationStatus.h"
#include "Core/Error.h"
#include "Geometry/CArmPose.h"

#include <chrono>

namespace mtfn {
namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
} // namespace

double suspectCostThreshold(const CaseRegistrationOptions& o) {
  if (o.suspectCost) return *o.suspectCost;
  return o.intensity.fineWeighting == PatchGradNccOptions::PatchWeighting::MovingSignal ? 0.35 : 0.95;
}

double nominalSod(const CArmSpec& carm) { return carm.sod.value_or(0.6 * carm.sid); }

LevelVolumes prepareLevelVolumes(const VolumeF& ctHU, const CArmSpec& carm, const FluoroCTRegistrationOptions& o,
                                 int threads) {
  LevelVolumes::Options lo;
  lo.attenuation.threads = threads;
  lo.levelRatio[o.coarseLevel] = o.coarseVolumeRatio;
  lo.levelRatio[o.fineLevel] = o.fineVolumeRatio;
  return LevelVolumes(ctHU, carm.camera(), nominalSod(carm), {o.coarseLevel, o.fineLevel}, lo);
}

Mat4 nominalPatientToSource(const CArmSpec& carm, const Vec3& ctCentre, std::vector<std::string>* notes) {
  const CArmSpec::Angles a = carm.angles.value_or(CArmSpec::Angles{});
  if (!carm.angles && notes) notes->push_back("carm.json has no angles: AP assumed");
  if (!carm.sod && notes)
    notes->push_back("carm.json has no sod: " + std::to_string(nominalSod(carm)) + " mm (0.6 SID) assumed");
  return invertRigid(
      sourceToLPSFromAngles(a.primary * M_PI / 180, a.secondary * M_PI / 180, nominalSod(carm), ctCentre));
}

Mat4 correctionFromResult(const RegistrationResult& r) {
  if (!r.FGToSource || !r.PatientToSource)
    throw InputError("correction: the reference result needs both FGToSource (PnP) and PatientToSource");
  const RegistrationStatus s = r.status;
  if (s == RegistrationStatus::FallbackNaive || s == RegistrationStatus::Failed || s == RegistrationStatus::Cancelled)
    throw InputError("correction: the reference registration has status '" + statusName(r.status) +
                     "', not a PnP-based result");
  return invertRigid(*r.FGToSource) * *r.PatientToSource;
}

CaseRegistrationReport registerCase(const CaseImage& image, const LevelVolumes* volumes, const Vec3& ctCentre,
                                    const CaseRegistrationOptions& o, const RunControl& control) {
  const auto t0 = Clock::now();
  if (o.method == RegistrationMethod::PoseOnly && !o.correctionPatientToFG)
    throw InputError("registration: pose-only needs a correction T_Patient^FG (correction.json)");
  const CArmCamera cam = image.carm.camera();
  CaseRegistrationReport rep;
  RegistrationResult& r = rep.result;
  if (o.method == RegistrationMethod::Pose)
    throw InputError("registration: method 'pose' is the C-arm pose alone (mtfn pose), not a registration");
  r.method = o.method;
  const auto cancelled = [&] { // no pose: nothing of a half-done registration is a result
    r.status = RegistrationStatus::Cancelled;
    r.PatientToSource.reset();
    r.similarityCost.reset();
    r.evaluations.reset();
    rep.notes.push_back("cancelled");
    r.seconds["total"] = since(t0);
    return rep;
  };
  if (control.cancelled()) return cancelled();
  // The C-arm pose takes ~2 % of the time of a registration (bench register).
  const bool intensity = o.method != RegistrationMethod::PoseOnly;
  const double poseShare = intensity ? 0.02 : 1;

  // 1. The start: the C-arm pose (PnP or given) composed with T_Patient^FG, or the nominal pose.
  bool naive = o.method == RegistrationMethod::Naive;
  Mat4 init = Mat4::Identity();
  if (!naive) {
    const Mat4& patientToFG =
        o.method == RegistrationMethod::PoseOnly ? *o.correctionPatientToFG : image.initPatientToFG;
    if (o.givenFGToSource) {
      r.FGToSource = *o.givenFGToSource;
      r.P = cam.projectionMatrix(*o.givenFGToSource);
      rep.notes.push_back("C-arm pose given, not estimated");
    } else {
      try {
        CArmPoseEstimate est =
            estimateCArmPose(image.fluoroLineIntegral, cam, image.frame, o.pose, cv::Mat(), control.part(0, poseShare));
        if (est.cancelled) return cancelled();
        r.FGToSource = est.FGToSource;
        r.P = est.projection(cam);
        r.fiducialsUsed = est.fiducialIds;
        r.reprojectionRmsPx = est.dlt ? est.dlt->rmsPx : est.pnpRmsPx;
        r.flags = est.flags;
        if (!est.flags.empty()) r.status = RegistrationStatus::Flagged;
        rep.notes.insert(rep.notes.end(), est.notes.begin(), est.notes.end());
        rep.pose = std::move(est);
      } catch (const ProcessingError& e) {
        r.flags.push_back("pose_failed");
        if (o.method == RegistrationMethod::PoseOnly) {
          r.status = RegistrationStatus::Failed;
          rep.notes.push_back(std::string("C-arm pose failed: ") + e.what());
          r.seconds["pose"] = r.seconds["total"] = since(t0);
          return rep;
        }
        rep.notes.push_back(std::string("C-arm pose failed, falling back to the naive start: ") + e.what());
        r.status = RegistrationStatus::FallbackNaive;
        naive = true;
      }
    }
    if (r.FGToSource) init = *r.FGToSource * patientToFG;
  }
  r.seconds["pose"] = since(t0);
  if (naive) init = nominalPatientToSource(image.carm, ctCentre, &rep.notes);

  if (o.method == RegistrationMethod::PoseOnly) {
    r.PatientToSource = init;
    r.seconds["total"] = since(t0);
    return rep;
  }

  if (!volumes) throw InputError("registration: " + methodName(r.method) + " needs the CT's level volumes");
  // 2. The intensity registration, the frame masked where the pose projects it.
  FluoroCTRegistrationOptions ro = o.intensity;
  if (naive) { // the nominal pose is far less certain than PnP + init.json
    ro.coarseSigma = o.naiveSigma;
    ro.populationSize = o.naivePopulation;
    ro.coarseMaxEvaluations = o.naiveMaxEvaluations;
    ro.searchHalfWidthMm.setZero(); // the paper's baseline: its wider CMA-ES, no grid
    ro.basinCheckMm = 0;            // nor a basin check
  }
  if (r.FGToSource && o.maskFrame && ro.mask.empty()) ro.mask = frameMask(image.frame, cam, *r.FGToSource, o.mask);
  const FluoroCTRegistrationResult res =
      registerFluoroToCT(image.fluoroLineIntegral, *volumes, ctCentre, init, ro, control.part(poseShare, 1));
  if (res.cancelled) return cancelled();
  r.PatientToSource = res.patientToSource;
  r.similarityCost = res.cost;
  r.evaluations = int(res.evaluations());
  r.seconds["coarse"] = res.coarseSeconds;
  r.seconds["fine"] = res.fineSeconds;
  rep.intensity = res;

  // 3. Quality report.
  const double suspectCost = suspectCostThreshold(o);
  const bool costSuspect = res.cost > suspectCost;
  const bool rmsSuspect = r.reprojectionRmsPx && *r.reprojectionRmsPx > o.suspectRmsPx;
  if (costSuspect || rmsSuspect) {
    r.flags.push_back("registration_suspect");
    if (r.status == RegistrationStatus::Ok) r.status = RegistrationStatus::Flagged;
    if (costSuspect)
      rep.notes.push_back("final similarity cost " + std::to_string(res.cost) + " above " +
                          std::to_string(suspectCost) +
                          ": the images barely correlate (or a neighbouring "
                          "vertebra was matched)");
    if (rmsSuspect)
      rep.notes.push_back("PnP reprojection RMS " + std::to_string(*r.reprojectionRmsPx) + " px above " +
                          std::to_string(o.suspectRmsPx) + " px");
  }
  r.seconds["total"] = since(t0);
  return rep;
}

} // namespace mtfn

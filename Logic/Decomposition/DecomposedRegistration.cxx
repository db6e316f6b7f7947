#include "Decomposition/DecomposedRegistration.h"

#include "Core/Error.h"

#include <algorithm>
#include <chrono>

namespace mtfn {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

} // namespace

CaseRegistrationReport registerCaseDecomposed(const CaseImage& image, const LevelVolumes* volumes, const Vec3& ctCentre,
                                              const CaseRegistrationOptions& options,
                                              const DecomposedRegistrationOptions& dopt, FluoroDecomposition* out,
                                              const RunControl& control) {
  const auto t0 = Clock::now();
  const CArmCamera cam = image.carm.camera();
  // 1. The pose on the raw image (or the given one).
  std::optional<CArmPoseEstimate> est;
  std::optional<Mat4> FGToSource = options.givenFGToSource;
  std::string poseError;
  if (!FGToSource && options.method != RegistrationMethod::Naive) {
    try {
      est = estimateCArmPose(image.fluoroLineIntegral, cam, image.frame, options.pose, cv::Mat(), control);
      FGToSource = est->FGToSource;
    } catch (const ProcessingError& e) { poseError = e.what(); }
  }
  const double poseSeconds = since(t0);

  // 2. The decomposition: seeded by the pose's projections, else by detection.
  const auto t1 = Clock::now();
  DecompositionOptions d = decompositionOptionsFor(cam, image.frame, FGToSource);
  d.blurSigmaPx = dopt.blurSigmaPx;
  d.threads = options.pose.threads;
  if (FGToSource) { // the pose's projections are good to about half a pixel, its sizes exact
    d.centrePriorPx = 0.5;
    d.radiusPrior = 0.02;
  }
  FluoroDecomposition dec =
      FGToSource ? decomposeFluoro(image.fluoroLineIntegral, predictedFiducials(image.frame, cam, *FGToSource),
                                   SeedKind::Predicted, d)
                 : decomposeFluoro(image.fluoroLineIntegral, d);
  const double decomposeSeconds = since(t1);

  // 3. The registration on the artifact-free image with that pose.
  CaseImage clean = image;
  clean.fluoroLineIntegral = dec.artifactFree;
  CaseRegistrationOptions o = options;
  if (!dopt.maskRemovedParts) o.mask.fiducials = o.mask.coils = false;
  if (FGToSource) o.givenFGToSource = FGToSource;
  // Without a pose, registerCase tries its own on the artifact-free image (no spheres
  // left): it fails and falls back to the naive start, as on the raw image.
  CaseRegistrationReport rep = registerCase(clean, volumes, ctCentre, o, control);
  RegistrationResult& r = rep.result;
  if (est) {
    // The pose was estimated here, not given: report it as registerCase would have.
    r.fiducialsUsed = est->fiducialIds;
    r.reprojectionRmsPx = est->dlt ? est->dlt->rmsPx : est->pnpRmsPx;
    r.P = est->projection(cam);
    r.flags.insert(r.flags.begin(), est->flags.begin(), est->flags.end());
    if (!est->flags.empty() && r.status == RegistrationStatus::Ok) r.status = RegistrationStatus::Flagged;
    if (*r.reprojectionRmsPx > options.suspectRmsPx &&
        std::find(r.flags.begin(), r.flags.end(), "registration_suspect") == r.flags.end()) {
      r.flags.push_back("registration_suspect");
      if (r.status == RegistrationStatus::Ok) r.status = RegistrationStatus::Flagged;
      rep.notes.push_back("PnP reprojection RMS " + std::to_string(*r.reprojectionRmsPx) + " px above " +
                          std::to_string(options.suspectRmsPx) + " px");
    }
    rep.notes.erase(std::remove(rep.notes.begin(), rep.notes.end(), std::string("C-arm pose given, not estimated")),
                    rep.notes.end());
    rep.notes.insert(rep.notes.begin(), est->notes.begin(), est->notes.end());
    rep.pose = std::move(est);
  } else if (!poseError.empty()) {
    rep.notes.insert(rep.notes.begin(), "C-arm pose on the raw image failed: " + poseError);
  }
  rep.notes.push_back("registered on the artifact-free image (" + std::to_string(dec.fiducials.size()) +
                      " fiducials, " + std::to_string(dec.coilTraces.size()) + " coil stretches removed)");
  for (const std::string& f : dec.flags) rep.notes.push_back("decomposition: " + f);
  r.seconds["pose"] = poseSeconds + (r.seconds.count("pose") ? r.seconds["pose"] : 0.0);
  r.seconds["decompose"] = decomposeSeconds;
  r.seconds["total"] = since(t0);
  if (out) *out = std::move(dec);
  return rep;
}

} // namespace mtfn

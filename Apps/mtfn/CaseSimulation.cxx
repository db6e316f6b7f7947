#include "CaseSimulation.h"

#include "CommandSupport.h"
#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CaseFolder.h"
#include "Simulation/TargetSampler.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace mtfn::cli {

namespace fs = std::filesystem;

CaseSummary simulateCaseFolder(const CaseRequest& r, const VolumeF& ct) {
  const fs::path dir(r.outDir);
  fs::create_directories(dir);
  const CArmCamera camera(r.width, r.height, r.sid, Vec2(r.pixelSpacing, r.pixelSpacing));
  if (r.scenario.sod >= r.sid) throw InputError("the SOD must be smaller than the SID");
  const CasePoses poses = makeCasePoses(r.scenario, ct.center());

  CaseSummary summary;
  SimulatedFluoro img;
  {
    ScopedTimer t("rendered " + std::to_string(r.width) + "x" + std::to_string(r.height) +
                  " simulated fluoroscopy (Siddon, frame, blur, Poisson)");
    img = simulateFluoro(ct, r.frame, camera, poses.patientToSource, poses.FGToSource, r.simulation);
    summary.renderSeconds = t.seconds();
  }

  CArmSpec carm;
  carm.width = r.width;
  carm.height = r.height;
  carm.pixelSpacing = Vec2(r.pixelSpacing, r.pixelSpacing);
  carm.sid = r.sid;
  carm.sod = r.scenario.sod;
  carm.angles = CArmSpec::Angles{r.scenario.primaryDeg, r.scenario.secondaryDeg};
  if (r.displayDomain) {
    if (r.simulation.photons > 60000) throw InputError("--photons above 60000 does not fit a 16-bit display image");
    carm.intensity = CArmSpec::Intensity::Display;
    carm.polarity = CArmSpec::Polarity::AttenuatingDark;
    carm.i0 = r.simulation.photons;
  } else {
    carm.intensity = CArmSpec::Intensity::LineIntegral;
  }
  CaseFolderContent content;
  content.ctPath = r.ctPath;
  content.carm = carm;
  content.fluoro = r.displayDomain ? img.counts : img.lineIntegral;
  content.previewLineIntegral = img.lineIntegral;
  content.frame = r.frame;
  content.initPatientToFG = poses.initPatientToFG;
  content.truth = CaseTruth{poses.FGToSource, poses.patientToSource};
  content.targets = r.targets.empty()
                        ? sampleBoneTargets(ct, camera, poses.patientToSource, r.targetCount, 300, r.scenario.seed)
                        : r.targets;
  writeCase(r.outDir, content);
  const std::vector<Vec3>& targets = content.targets;

  // Provenance: how this case was made, so a run can be reproduced.
  const auto& s = r.scenario;
  nlohmann::json j = {
      {"format", "mtfn-simulation/1"},
      {"ct", fs::absolute(r.ctPath).string()},
      {"primary_deg", s.primaryDeg},
      {"secondary_deg", s.secondaryDeg},
      {"sid", r.sid},
      {"sod", s.sod},
      {"fg_depth", s.fgDepth},
      {"patient_shift", {s.patientShift.x(), s.patientShift.y(), s.patientShift.z()}},
      {"patient_rotation_deg", {s.patientRotationDeg.x(), s.patientRotationDeg.y(), s.patientRotationDeg.z()}},
      {"init_error_mm", s.initErrorMm},
      {"init_error_deg", s.initErrorDeg},
      {"seed", s.seed},
      {"photons", r.simulation.photons},
      {"noise", r.simulation.noise},
      {"focal_spot_mm", r.simulation.focalSpot},
      {"mu_water", r.simulation.muWater},
      {"mu_air", r.simulation.muAir},
      {"frame_included", r.simulation.includeFrame},
      {"projector", "siddon"}};
  writeTextAtomically((dir / "simulation.json").string(), j.dump(2) + "\n");

  for (const Fiducial& f : r.frame.fiducials) {
    const Vec3 p = transformPoint(poses.FGToSource, f.center);
    if (p.z() <= 0) continue;
    const Vec2 uv = camera.project(p);
    summary.fiducialsInView += uv.x() >= 0 && uv.y() >= 0 && uv.x() <= r.width - 1 && uv.y() <= r.height - 1;
  }
  summary.targets = static_cast<int>(targets.size());
  return summary;
}

} // namespace mtfn::cli

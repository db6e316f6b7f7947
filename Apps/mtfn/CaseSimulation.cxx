#include "CaseSimulation.h"

#include "Case/DisplayWindow.h"
#include "CommandSupport.h"
#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CaseIO.h"
#include "IO/FileName.h"
#include "IO/ImageIO.h"
#include "Simulation/TargetSampler.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>

namespace mtfn::cli {

namespace fs = std::filesystem;

namespace {

/// An 8-bit picture to look at (not read by anything).
void writePreview(const cv::Mat& L, const std::string& path) {
  cv::Mat p;
  windowForDisplay(L).convertTo(p, CV_32F);
  writeImage(p, path, ImageDepth::UInt8);
}

} // namespace

void linkCaseCT(const std::string& ctPath, const fs::path& dir) {
  const fs::path ct = fs::absolute(ctPath);
  std::string name = "ct";
  if (!fs::is_directory(ct)) {
    // The whole .nii.gz, else the last extension only: a stem may have dots of its own
    // (the experiments' phantom2-183x140x399-1.6x1.6x1_ct.nrrd).
    const std::string ext = hasExtension(ct.string(), ".nii.gz") ? ".nii.gz" : ct.extension().string();
    if (ext.empty()) throw InputError(ctPath + ": the CT file has no extension");
    name += ext;
  }
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ct.", 0) == 0 || e.path().filename() == "ct") fs::remove(e.path());
  fs::create_symlink(fs::relative(ct, fs::absolute(dir)), dir / name);
}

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
  // Remove a previous run's image of the other domain so the folder holds one fluoro.
  for (const char* old : {"fluoro.png", "fluoro.mha"}) fs::remove(dir / old);
  if (r.displayDomain) {
    if (r.simulation.photons > 60000) throw InputError("--photons above 60000 does not fit a 16-bit display image");
    carm.intensity = CArmSpec::Intensity::Display;
    carm.polarity = CArmSpec::Polarity::AttenuatingDark;
    carm.i0 = r.simulation.photons;
    writeImage(img.counts, (dir / "fluoro.png").string(), ImageDepth::UInt16);
  } else {
    carm.intensity = CArmSpec::Intensity::LineIntegral;
    writeImage(img.lineIntegral, (dir / "fluoro.mha").string(), ImageDepth::Float32);
  }
  writePreview(img.lineIntegral, (dir / "preview.png").string());
  writeCArm(carm, (dir / "carm.json").string());
  writeFrame(r.frame, (dir / "frame.json").string());
  writeInitPose(poses.initPatientToFG, (dir / "init.json").string());
  writeTruth({poses.FGToSource, poses.patientToSource}, (dir / "truth.json").string());
  const std::vector<Vec3> targets =
      r.targets.empty() ? sampleBoneTargets(ct, camera, poses.patientToSource, r.targetCount, 300, r.scenario.seed)
                        : r.targets;
  writeTargets(targets, (dir / "targets.csv").string());
  linkCaseCT(r.ctPath, dir);

  // Provenance: how this case was made, so a run can be reproduced.
  const auto& s = r.scenario;
  nlohmann::json j = {{"format", "mtfn-simulation/1"},
                      {"ct", fs::absolute(r.ctPath).string()},
                      {"primary_deg", s.primaryDeg}, {"secondary_deg", s.secondaryDeg},
                      {"sid", r.sid}, {"sod", s.sod}, {"fg_depth", s.fgDepth},
                      {"patient_shift", {s.patientShift.x(), s.patientShift.y(), s.patientShift.z()}},
                      {"patient_rotation_deg", {s.patientRotationDeg.x(), s.patientRotationDeg.y(), s.patientRotationDeg.z()}},
                      {"init_error_mm", s.initErrorMm}, {"init_error_deg", s.initErrorDeg}, {"seed", s.seed},
                      {"photons", r.simulation.photons}, {"noise", r.simulation.noise},
                      {"focal_spot_mm", r.simulation.focalSpot}, {"mu_water", r.simulation.muWater},
                      {"mu_air", r.simulation.muAir}, {"frame_included", r.simulation.includeFrame},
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

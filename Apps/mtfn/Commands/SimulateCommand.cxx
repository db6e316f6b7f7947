// mtfn simulate: render an evaluation case folder from a CT, the mounting frame and a C-arm pose.
#include "CaseSimulation.h"
#include "CommandSupport.h"

#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"

#include <iostream>

namespace mtfn::cli {
namespace {

struct SimulateOptions {
  CaseRequest request;
  std::string frameFile, targetsFile;
  std::vector<double> move, moveRot;
  std::string domain = "display";
  bool noFrame = false, noNoise = false;
};

void run(SimulateOptions& o) {
  CaseRequest& r = o.request;
  r.frame = readFrame(o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile);
  if (!o.targetsFile.empty()) r.targets = readTargets(o.targetsFile);
  if (!o.move.empty()) r.scenario.patientShift = Vec3(o.move[0], o.move[1], o.move[2]);
  if (!o.moveRot.empty()) r.scenario.patientRotationDeg = Vec3(o.moveRot[0], o.moveRot[1], o.moveRot[2]);
  r.displayDomain = o.domain == "display";
  r.simulation.includeFrame = !o.noFrame;
  r.simulation.noise = !o.noNoise;
  r.simulation.seed = r.scenario.seed;
  VolumeF ct;
  {
    ScopedTimer t("read CT " + r.ctPath);
    ct = readVolume(r.ctPath);
  }
  const CaseSummary s = simulateCaseFolder(r, ct);
  std::cout << "case " << r.outDir << ": " << s.fiducialsInView << " of " << r.frame.fiducials.size()
            << " fiducials in view, " << s.targets << " targets\n";
}

void addSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CaseRequest& r = o->request;
  auto* sub = app.add_subcommand("simulate", "Render an evaluation case (Docs/Formats.md) from a CT and a C-arm pose");
  sub->add_option("--ct", r.ctPath, "Patient CT (HU): NRRD, MHA, NIfTI or a DICOM folder")
      ->required()
      ->check(CLI::ExistingPath);
  sub->add_option("-o,--out", r.outDir, "Case folder to write")->required();
  sub->add_option("--frame", o->frameFile, "Mounting-frame definition (default: the bundled 19-fiducial frame)");
  sub->add_option("--primary", r.scenario.primaryDeg, "Primary angle, deg (LAO > 0, RAO < 0)")->capture_default_str();
  sub->add_option("--secondary", r.scenario.secondaryDeg, "Secondary angle, deg (CRA > 0, CAU < 0)")
      ->capture_default_str();
  sub->add_option("--sid", r.sid, "Source-image distance, mm")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--sod", r.scenario.sod, "Source-isocentre distance, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--width", r.width, "Detector width, px")->capture_default_str()->check(CLI::Range(1, 8192));
  sub->add_option("--height", r.height, "Detector height, px")->capture_default_str()->check(CLI::Range(1, 8192));
  sub->add_option("--pixel-spacing", r.pixelSpacing, "Detector pixel spacing, mm")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--fg-depth", r.scenario.fgDepth, "FG origin below (posterior of) the isocentre, mm")
      ->capture_default_str();
  sub->add_option("--move", o->move, "Patient movement on the table X Y Z (mm, LPS)")->expected(3);
  sub->add_option("--move-rot", o->moveRot, "Patient rotation about the CT centre RX RY RZ (deg)")->expected(3);
  sub->add_option("--init-error-mm", r.scenario.initErrorMm, "Translation error of init.json, mm")
      ->capture_default_str();
  sub->add_option("--init-error-deg", r.scenario.initErrorDeg, "Rotation error of init.json, deg")
      ->capture_default_str();
  sub->add_option("--photons", r.simulation.photons, "Photons per pixel without attenuation")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--focal-spot", r.simulation.focalSpot, "Focal-spot size (FWHM), mm")->capture_default_str();
  sub->add_option("--seed", r.scenario.seed, "Seed of the noise and of the init perturbation")->capture_default_str();
  sub->add_option("--targets", o->targetsFile, "targets.csv to use (default: bone points sampled from the CT)");
  sub->add_option("--n-targets", r.targetCount, "Number of sampled bone targets")->capture_default_str();
  sub->add_option("--domain", o->domain, "fluoro image: display (16-bit PNG counts) or line_integral (float MHA)")
      ->capture_default_str()
      ->check(CLI::IsMember({"display", "line_integral"}));
  sub->add_flag("--no-frame", o->noFrame, "Leave the mounting frame out of the image");
  sub->add_flag("--no-noise", o->noNoise, "No Poisson noise");
  sub->add_option("--threads", r.simulation.threads, "Threads (0 = all cores)");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"simulate", &addSimulateCommand};
} // namespace
} // namespace mtfn::cli

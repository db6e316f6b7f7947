// mtfn simulate-session: a recorded navigation session as PlusServer would record it, for
// `mtfn serve` and `mtfn navigate`: a needle moving from an entry point to a target in the
// CT, tracked at the tracker's rate, and the C-arm monitor showing the last X-ray shot
// (Docs/OpenIGTLink.md). Beside the Plus sequence: session.json (the truth), one evaluation
// case folder per shot, and what navigate reads (TrackerToFG.json from a simulated pyramid
// digitisation, carm.json, frame.json, init.json, the CT link; Docs/Navigation.md).
#include "CommandSupport.h"
#include "SessionSimulation.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

namespace fs = std::filesystem;

struct SessionOptions {
  SessionRequest request;
  std::string frameFile, pyramidFile;
  std::vector<double> entry, target;
  bool json = false;
};

std::string quoted(const std::string& s) { return s.find_first_of(" '\"\\$") == std::string::npos ? s : "'" + s + "'"; }

void run(SessionOptions o) {
  SessionRequest& r = o.request;
  r.framePath = o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile;
  r.frame = readFrame(r.framePath);
  r.pyramid = readPyramid(o.pyramidFile.empty() ? resourcesDir() + "/Phantoms/Pyramid13.pyramid.json" : o.pyramidFile);
  if (!o.entry.empty()) r.entry = Vec3(o.entry[0], o.entry[1], o.entry[2]);
  if (!o.target.empty()) r.target = Vec3(o.target[0], o.target[1], o.target[2]);
  fs::create_directories(r.outDir);
  VolumeF ct;
  if (r.ctPath.empty()) {
    // The demo's torso (the paper's field of view on a grid halved in each direction).
    ScopedTimer t("torso phantom (no --ct)");
    PhantomGrid g;
    g.size = {183, 140, 399};
    g.spacing = Vec3(1.6, 1.6, 1.0);
    g.threads = r.threads;
    ct = generateTorsoPhantom(g);
    for (float& x : ct.voxels) x = std::nearbyint(x);
    r.ctPath = (fs::path(r.outDir) / "torso_ct.nrrd").string();
    writeVolume(ct, r.ctPath, VoxelType::Int16);
  } else {
    ScopedTimer t("read CT " + r.ctPath);
    ct = readVolume(r.ctPath);
  }
  const SessionSummary s = simulateSession(r, ct);
  std::string nav = "mtfn navigate --port 18944";
  for (const auto& a : s.navigateArguments) nav += " " + quoted(a);
  nav += " --out " + quoted((fs::path(r.outDir) / "navigation").string());
  if (o.json) {
    std::cout << nlohmann::json{{"out", r.outDir},
                                {"recording", s.recording},
                                {"frames", s.frames},
                                {"images", s.images},
                                {"shots", s.shotPrimary.size()},
                                {"shot_primary_deg", s.shotPrimary},
                                {"fiducials_in_view", s.fiducialsInView},
                                {"calibration", s.calibration},
                                {"calibration_fre_mm", s.calibrationFit.fit.freMm},
                                {"calibration_error_at_target_mm", s.calibrationErrorAtTargetMm},
                                {"navigate_arguments", s.navigateArguments}}
                     .dump()
              << std::endl;
    return;
  }
  std::cout << "session " << s.recording << ": " << s.frames << " tracker frames at " << r.trackerRate << " Hz over "
            << r.duration << " s, " << s.images << " monitor frames at " << r.monitorFps << " fps showing "
            << s.shotPrimary.size() << " X-ray shot(s) (primary";
  for (double a : s.shotPrimary) std::cout << " " << a;
  std::cout << " deg); truth in " << s.truth << "\n"
            << "calibration " << s.calibration << ": TrackerToFG from " << s.calibrationFit.ids.size()
            << " pyramid spheres, FRE " << s.calibrationFit.fit.freMm << " mm, " << s.calibrationErrorAtTargetMm
            << " mm off the truth at the target\n"
            << "serve and navigate it:\n  mtfn serve " << quoted(s.recording) << " --wait-for-client &\n  " << nav
            << "\n";
}

void addSimulateSessionCommand(CLI::App& app) {
  auto o = std::make_shared<SessionOptions>();
  SessionRequest& r = o->request;
  auto* cmd = app.add_subcommand(
      "simulate-session",
      "Simulate a recorded navigation session (Plus sequence for mtfn serve): a tracked needle moving from an entry point "
      "to a target in the CT, the C-arm monitor showing the last X-ray shot; session.json holds the truth, shot_<k>/ an "
      "evaluation case per shot, and TrackerToFG.json, carm.json, frame.json, init.json and the CT link what mtfn "
      "navigate needs (the command to run is printed).");
  cmd->add_option("--ct", r.ctPath, "Patient CT in HU (default: the torso phantom, written to OUT/torso_ct.nrrd)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--out", r.outDir, "Output folder")->required();
  cmd->add_option("--frame", o->frameFile, "Mounting-frame definition (default: the bundled 19-fiducial frame)");
  cmd->add_option("--pyramid", o->pyramidFile, "Calibration pyramid definition (default: the bundled 13 spheres)");
  cmd->add_option("--pyramid-ct", r.pyramidCtPath,
                  "CT of the pyramid on the frame: the calibration locates the spheres in it (default: their "
                  "nominal positions)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--digitiser-noise", r.digitiserNoiseMm, "Stylus noise per axis on the pyramid spheres, mm")
      ->capture_default_str();
  cmd->add_option("--duration", r.duration, "Session length, s")->capture_default_str();
  cmd->add_option("--tracker-rate", r.trackerRate, "Tracker samples per second")->capture_default_str();
  cmd->add_option("--monitor-fps", r.monitorFps, "Monitor frames per second (<= tracker rate)")->capture_default_str();
  cmd->add_option("--shots", r.shots, "Times of the X-ray shots, s")->capture_default_str();
  cmd->add_option("--shot-primary", r.shotPrimary,
                  "C-arm primary angle of each shot, deg (default: --primary + k x --shot-step)");
  cmd->add_option("--primary", r.primary, "C-arm primary angle of the first shot, deg (LAO > 0)")
      ->capture_default_str();
  cmd->add_option("--shot-step", r.shotStep, "C-arm move between shots, deg of primary angle")->capture_default_str();
  cmd->add_option("--secondary", r.secondary, "C-arm secondary angle, deg (CRA > 0)")->capture_default_str();
  cmd->add_option("--entry", o->entry, "Needle entry point X Y Z (CT LPS mm; default: target + (30, -60, 20))")
      ->expected(3);
  cmd->add_option("--target", o->target, "Needle target X Y Z (CT LPS mm; default: the CT centre)")->expected(3);
  cmd->add_option("--insert-start", r.insertStart, "When the needle leaves the entry point, s")->capture_default_str();
  cmd->add_option("--insert-end", r.insertEnd, "When it reaches the target, s (default: duration - 1)");
  cmd->add_option("--size", r.size, "Monitor image width = height, px")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  cmd->add_option("--pixel-spacing", r.pixelSpacing, "mm per pixel at the detector")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sid", r.sid, "Source-image distance, mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--sod", r.sod, "Source-isocentre distance, mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--photons", r.photons, "Photons per pixel without attenuation")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", r.seed, "Noise seed")->capture_default_str();
  cmd->add_option("--threads", r.threads, "Rendering threads (0 = all cores)");
  cmd->add_flag("--json", o->json, "One JSON line on stdout");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"simulate-session", &addSimulateSessionCommand};
} // namespace
} // namespace mtfn::cli

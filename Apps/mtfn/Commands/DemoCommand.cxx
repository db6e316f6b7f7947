// mtfn demo: the main job on built-in data. Generates the digital phantoms, simulates an
// evaluation case of the endoleak-like torso seen through the mounting frame, estimates the
// C-arm pose from the fiducials and registers the image to the CT ('ours'); then the whole
// mission live: a simulated navigation session (tracker calibration on the pyramid, a needle
// along a planned path, two X-ray shots) replayed by the PlusServer-like server and navigated
// through the OpenIGTLink client, with its errors against the truth (Docs/Navigation.md).
#include "BackgroundReplay.h"
#include "CaseSimulation.h"
#include "CommandSupport.h"
#include "LiveNavigation.h"
#include "SessionSimulation.h"

#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Registration/CaseRegistration.h"
#include "Registration/Metrics.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

struct DemoOptions {
  std::string out = "out/demo";
  bool full = false;
  int threads = 0;
};

void roundHU(VolumeF& v) {
  for (float& x : v.voxels) x = std::nearbyint(x);
}

std::string f(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

/// Step 5: the live mission on the torso, its pyramid CT for the tracker calibration.
void liveNavigation(const std::filesystem::path& out, const std::string& torsoPath, const VolumeF& torso,
                    const std::string& pyramidPath, const FrameDefinition& frame, const PyramidDefinition& pyramid,
                    int threads) {
  namespace fs = std::filesystem;
  SessionRequest r;
  r.ctPath = torsoPath;
  r.outDir = (out / "session").string();
  r.frame = frame;
  r.framePath = resourcesDir() + "/Frames/MountingFrame19.frame.json";
  r.pyramid = pyramid;
  r.pyramidCtPath = pyramidPath;
  r.duration = 6;
  r.shots = {0.0, 3.0};
  r.shotPrimary = {0.0, 8.0};                   // AP, then the C-arm moved 8 degrees with the patient still
  r.firstShotCase = (out / "case_ap").string(); // step 2's AP image: the same view, not rendered twice
  r.insertStart = 0.5;
  r.insertEnd = 5.5;
  r.threads = threads;
  std::cout << "\n5. Live navigation over OpenIGTLink (Docs/Navigation.md)\n";
  const SessionSummary ss = simulateSession(r, torso);
  const auto& cal = ss.calibrationFit;
  std::cout << "   calibration       session/TrackerToFG.json: stylus (0.25 mm noise) on the " << cal.ids.size()
            << " pyramid spheres located in pyramid_ct.nrrd, FRE " << f(cal.fit.freMm, 2) << " mm, leave-one-out TRE "
            << f(cal.fit.treLeaveOneOutRmsMm, 2) << " mm; " << f(ss.calibrationErrorAtTargetMm, 2)
            << " mm off the true TrackerToFG at the target\n"
            << "   session           session/session.igs.mha: " << ss.frames << " tracker frames (40 Hz, "
            << f(r.duration, 0) << " s), " << ss.images << " monitor frames (10 fps, " << r.size << "x" << r.size
            << " px) showing shots at 0 s (AP) and 3 s (LAO 8); needle from entry to target in 5 s; truth "
               "session/session.json\n";

  // Looping, as a PlusServer keeps streaming: the run ends once 240 tool updates (6 s at
  // 40 Hz, the needle's whole path) were navigated on a registered shot, however long the
  // first (cold) registration takes on this machine.
  igtlink::ReplayOptions ro;
  ro.waitForClient = true;
  ro.loop = true;
  BackgroundReplay server(ss.recording, ro);
  LiveNavigationRequest q;
  q.port = server.port();
  q.out = (out / "navigation").string();
  q.duration = 300;
  q.stopAfterSettled = 240;
  q.overlayEvery = 1.0;
  NavigationConfig& c = q.config;
  c.carm = readCArm(ss.carm);
  c.frame = readFrame(ss.frame);
  c.trackerToFG = cal.trackerToFG;
  c.initialPatientToFG = readInitPose(ss.init);
  c.target = ss.target;
  c.monitorGamma = ss.monitorGamma;
  q.truth = readSessionTruth(ss.truth);
  q.ct = std::shared_ptr<const VolumeF>(&torso, [](const VolumeF*) {}); // the demo owns it
  std::cout << "   mtfn serve's server on 127.0.0.1:" << q.port
            << " replays it; the navigation reads it through the OpenIGTLink client\n";
  const LiveNavigationSummary s = navigateLive(q);
  server.stop();
  // Each shot's registration against the truth in what Eq. 2 uses, T_Patient^FG, at the
  // target; shots that came while the cold registration ran were superseded by the newest.
  int expected = 0;
  for (const ShotReport& sh : s.shots) {
    if (sh.index > expected) {
      const std::string which =
          std::to_string(expected) + (sh.index - 1 > expected ? "-" + std::to_string(sh.index - 1) : std::string());
      std::cout << "   shot " << which << std::string(std::max<size_t>(1, 13 - which.size()), ' ')
                << "superseded by a newer shot while the worker was busy\n";
    }
    expected = sh.index + 1;
    std::cout << "   shot " << sh.index << (sh.index < 10 ? "            " : "           ") << sh.fiducials << " of "
              << frame.fiducials.size() << " fiducials, PnP " << f(sh.pnpRmsPx, 2) << " px";
    if (sh.registered) {
      const Mat4 p2fg = invertRigid(sh.FGToSource) * sh.patientToSource;
      const Vec3 at = ss.target;
      const double err = (transformPoint(p2fg, at) - transformPoint(q.truth->patientToFG, at)).norm();
      std::cout
          << "; registration " << (sh.warmStart ? "warm" : "cold") << " in " << f(sh.seconds, 2)
          << " s (shot on the monitor -> in use " << f(sh.shotToReadySeconds, 2) << " s), "
          << (sh.warmStart
                  ? ""
                  : "from " +
                        f((transformPoint(c.initialPatientToFG, at) - transformPoint(q.truth->patientToFG, at)).norm(),
                          2) +
                        " mm (init.json) ")
          << "to " << f(err, 2) << " mm off the truth at the target";
      if (sh.fusedCount > 1)
        std::cout << " (the mean of " << sh.fusedCount << " in use: "
                  << f((transformPoint(sh.patientToFGInUse, at) - transformPoint(q.truth->patientToFG, at)).norm(), 2)
                  << " mm)";
    }
    if (sh.cancelled) std::cout << "; cancelled by a newer shot";
    for (const auto& fl : sh.flags) std::cout << " [" << fl << "]";
    std::cout << "\n";
  }
  std::cout << "   tip along the path Eq. 2 (3D, CT mm) error p50 " << f(s.tipError3dMm.p50, 2) << " mm, max "
            << f(s.tipError3dMm.max, 2) << " mm over " << s.tipError3dMm.n << " updates; Eq. 1 (2D) p50 "
            << f(s.tipError2dPx.p50, 2) << " px (" << f(s.tipError2dMm.p50, 2) << " mm at the detector), max "
            << f(s.tipError2dPx.max, 2) << " px; Eq. 1's mean " << f(s.tipError2dMm.mean, 2)
            << " mm at the detector splits into the pose's share " << f(s.tipError2dPoseMm.mean, 2)
            << " mm and the calibration's " << f(s.tipError2dCalibrationMm.mean, 2)
            << " mm; the pose on the roadmap experiment's needles (40-140 mm above the frame) "
            << f(s.roadmapGridPoseMm.mean, 2) << " mm\n"
            << "   latency           socket read -> Eq. 1/Eq. 2 updated: p50 " << f(s.latencyMs.p50, 2) << " ms, p99 "
            << f(s.latencyMs.p99, 2) << " ms (" << s.latencyMs.n << "); during a registration p50 "
            << f(s.latencyBusyMs.p50, 2) << " ms, p99 " << f(s.latencyBusyMs.p99, 2) << " ms (" << s.latencyBusyMs.n
            << ")\n"
            << "   received          " << s.messages << " messages, " << s.badCrc << " bad CRC, " << s.malformed
            << " malformed, " << s.connects << " connection\n"
            << "   navigation/       pose_log.csv, registration_report.json, tip_path.png, overlays/ (" << s.overlays
            << " PNGs), reslices/ (" << s.reslices.size() << ": axial, sagittal, coronal, needle)\n";
}

void run(const DemoOptions& o) {
  namespace fs = std::filesystem;
  const fs::path out(o.out);
  fs::create_directories(out / "phantoms");
  ScopedTimer total("demo total");
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const PyramidDefinition pyramid = readPyramid(resourcesDir() + "/Phantoms/Pyramid13.pyramid.json");

  std::cout << "MTFluoroNav demo -> " << fs::absolute(out).string() << "\n\n1. Digital phantoms (CT, HU, int16)\n";
  PhantomGrid g;
  g.threads = o.threads;
  g.size = {260, 260, 120};
  g.spacing = Vec3(0.5, 0.5, 0.5);
  {
    VolumeF v = generateFramePhantom(frame, g);
    roundHU(v);
    writeVolume(v, (out / "phantoms/frame_ct.nrrd").string(), VoxelType::Int16);
    std::cout << "   frame_ct.nrrd     mounting frame, " << frame.fiducials.size()
              << " Al fiducials, 260x260x120 @ 0.5 mm\n";
  }
  g.size = {260, 260, 220};
  const std::string pyramidPath = (out / "phantoms/pyramid_ct.nrrd").string();
  {
    VolumeF v = generatePyramidPhantom(pyramid, &frame, g);
    roundHU(v);
    writeVolume(v, pyramidPath, VoxelType::Int16);
    std::cout << "   pyramid_ct.nrrd   pyramid with " << pyramid.spheres.size() << " acetal spheres on the frame\n";
  }
  // The paper's torso grid is 365 x 280 x 797 at 0.8 x 0.8 x 0.5 mm; the demo halves it
  // in each direction (same field of view) unless --full.
  g.size = o.full ? std::array<int, 3>{365, 280, 797} : std::array<int, 3>{183, 140, 399};
  g.spacing = o.full ? Vec3(0.8, 0.8, 0.5) : Vec3(1.6, 1.6, 1.0);
  TorsoPhantomInfo info;
  const std::string torsoPath = (out / "phantoms/torso_ct.nrrd").string();
  VolumeF torso;
  {
    ScopedTimer t("torso phantom");
    torso = generateTorsoPhantom(g, &info);
    roundHU(torso);
    writeVolume(torso, torsoPath, VoxelType::Int16);
  }
  std::cout << "   torso_ct.nrrd     endoleak-like torso " << g.size[0] << "x" << g.size[1] << "x" << g.size[2] << " @ "
            << g.spacing.x() << "x" << g.spacing.y() << "x" << g.spacing.z() << " mm, " << info.stentCrossings.size()
            << " stent crossings\n";

  std::cout << "\n2. Simulated fluoroscopy case (AP, SID 1000 mm, SOD 600 mm, 1017x1017 px at 0.29 mm, "
               "2000 photons)\n";
  CaseRequest r;
  r.ctPath = torsoPath;
  r.outDir = (out / "case_ap").string();
  r.frame = frame;
  r.targets = info.stentCrossings; // the paper's targets: stent wire intersections
  r.simulation.threads = o.threads;
  const CaseSummary s = simulateCaseFolder(r, torso);
  const EvaluationCase c = readCase(r.outDir); // read back what was written: the case is complete
  double lmin, lmax;
  cv::minMaxLoc(c.fluoroLineIntegral, &lmin, &lmax);
  std::cout << "   case_ap/          ct.nrrd -> ../phantoms/torso_ct.nrrd, fluoro.png, carm.json, frame.json,\n"
            << "                     init.json, truth.json, targets.csv, simulation.json\n"
            << "   " << s.fiducialsInView << " of " << frame.fiducials.size() << " fiducials in view, "
            << c.targets.size() << " targets, line integral " << lmin << ".." << lmax << ", rendered in "
            << s.renderSeconds << " s\n";

  std::cout << "\n3. C-arm pose from the fiducials (detect, match without prior, DLT, PnP)\n";
  const CArmCamera cam = c.carm.camera();
  { // the pose step alone is timed
    ScopedTimer poseTimer("pose");
    try {
      const CArmPoseEstimate e = estimateCArmPose(c.fluoroLineIntegral, cam, c.frame);
      const Mat4 err = e.FGToSource * invertRigid(c.truth->FGToSource);
      const Vec3 centre(0, 0, 20); // mid-frame, FG mm
      std::cout << "   " << e.fiducialIds.size() << " of " << c.frame.fiducials.size() << " fiducials matched ("
                << e.detections.size() << " blobs), PnP RMS " << e.pnpRmsPx << " px; against truth.json: rotation "
                << rotationAngle(err.topLeftCorner<3, 3>()) * 180 / M_PI << " deg, frame centre "
                << (transformPoint(e.FGToSource, centre) - transformPoint(c.truth->FGToSource, centre)).norm()
                << " mm (" << (cam.project(e.FGToSource, centre) - cam.project(c.truth->FGToSource, centre)).norm()
                << " px in the image)";
      if (!e.flags.empty()) {
        std::cout << "; flags:";
        for (const auto& f : e.flags) std::cout << " " << f;
      }
      std::cout << "\n";
    } catch (const ProcessingError& e) { std::cout << "   no pose: " << e.what() << "\n"; }
  }

  std::cout << "\n4. Fluoro-CT registration, 'ours' (PnP pose x init.json, CMA-ES at level 8, BOBYQA at level 4)\n";
  CaseRegistrationOptions ro;
  ro.intensity.threads = o.threads;
  const LevelVolumes volumes = prepareLevelVolumes(torso, c.carm, ro.intensity, o.threads);
  const CaseRegistrationReport rep =
      registerCase(CaseImage{c.fluoroLineIntegral, c.carm, c.frame, c.initPatientToFG}, &volumes, torso.center(), ro);
  const RegistrationResult& res = rep.result;
  writeResult(res, (fs::path(r.outDir) / "result.json").string());
  const RegistrationMetrics m = evaluateRegistration(c.targets, cam, c.truth->PatientToSource, c.truth->FGToSource,
                                                     res.PatientToSource, res.FGToSource);
  std::cout << "   status " << statusName(res.status) << ", " << (res.evaluations ? *res.evaluations : 0)
            << " evaluations in " << res.seconds.at("total") << " s; mPD ";
  if (res.FGToSource) // the start: PnP pose x init.json
    std::cout << meanProjectionDistance(c.targets, c.truth->PatientToSource, *res.FGToSource * c.initPatientToFG, cam)
              << " mm at the start -> ";
  std::cout << m.mPD.value_or(-1) << " mm, mTRE " << m.mTRE.value_or(-1)
            << " mm over the stent crossings (case_ap/result.json; `mtfn evaluate` gives the same)\n";
  for (const auto& n : rep.notes) std::cout << "   note: " << n << "\n";

  liveNavigation(out, torsoPath, torso, pyramidPath, frame, pyramid, o.threads);
}

void addDemoCommand(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* sub = app.add_subcommand(
      "demo",
      "Run the demo on built-in data: phantoms, a simulated case, its C-arm pose and registration, then live "
      "navigation of a simulated session through the replay server and the OpenIGTLink client");
  sub->add_option("-o,--out", o->out, "Output folder")->capture_default_str();
  sub->add_flag("--full", o->full, "Torso at the paper's full size (365x280x797)");
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"demo", &addDemoCommand};
} // namespace
} // namespace mtfn::cli

// mtfn demo: the main job on built-in data. Generates the digital phantoms, simulates an
// evaluation case of the endoleak-like torso seen through the mounting frame, estimates the
// C-arm pose from the fiducials and registers the image to the CT ('ours').
#include "CaseSimulation.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Registration/CaseRegistration.h"
#include "Registration/Metrics.h"

#include <cmath>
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
  {
    VolumeF v = generatePyramidPhantom(pyramid, &frame, g);
    roundHU(v);
    writeVolume(v, (out / "phantoms/pyramid_ct.nrrd").string(), VoxelType::Int16);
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
}

void addDemoCommand(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto* sub = app.add_subcommand(
      "demo", "Run the demo on built-in data: phantoms, a simulated case, its C-arm pose and registration");
  sub->add_option("-o,--out", o->out, "Output folder")->capture_default_str();
  sub->add_flag("--full", o->full, "Torso at the paper's full size (365x280x797)");
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"demo", &addDemoCommand};
} // namespace
} // namespace mtfn::cli

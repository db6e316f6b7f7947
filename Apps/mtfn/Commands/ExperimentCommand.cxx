// mtfn experiment fiducial-count | roadmap: the paper's C-arm pose experiments on
// simulated images (Evaluation/PoseStudy.h), printed as tables (results recorded in
// Docs/Experiments-Pose.md).
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Parallel.h"
#include "Evaluation/PoseStudy.h"
#include "IO/CaseIO.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace mtfn::cli {
namespace {

constexpr double kDeg = M_PI / 180;

VolumeF patient(const PoseStudyOptions& o) {
  if (!o.anatomy) return VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f);
  PhantomGrid g;
  g.size = {183, 140, 200};
  g.spacing = Vec3(1.6, 1.6, 2.0);
  return generateTorsoPhantom(g);
}

void fiducialCount(const PoseStudyOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const FiducialCountStudy s = runFiducialCountStudy(patient(o), frame, o, [](const std::string& m) { log(m); });
  std::printf(
      "fiducial-count study: %d views (LAO/RAO -30..30 x CRA/CAU -10..10), %d subsets per group and view, %s, "
      "%g photons\n",
      s.views, o.trials, o.anatomy ? "with the torso" : "residual-like images (frame only)", o.photons);
  std::printf("%-8s %6s %18s %22s %16s %6s\n", "group", "poses", "rotation err (deg)", "translation err (mm)",
              "reproj RMS (px)", "fails");
  for (const FiducialCountGroup& g : s.groups)
    std::printf("%-8s %6d %9.3f +- %5.3f %12.2f +- %6.2f %8.2f +- %5.2f %6d\n", g.name.c_str(), g.rotationDeg.n,
                g.rotationDeg.mean(), g.rotationDeg.sd(), g.translationMm.mean(), g.translationMm.sd(),
                g.reprojectionPx.mean(), g.reprojectionPx.sd(), g.failures.n);
}

void roadmapStudy(const PoseStudyOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const VolumeF ct = patient(o);
  std::printf(
      "virtual augmentation (2D navigation): %d images per view (own quantum noise), %d needle poses each "
      "(tip and a point 50 mm up its shaft), tracker noise 0.1 mm per axis, %s, %g photons\n",
      o.images, o.trials, o.anatomy ? "with the torso" : "residual-like images (frame only)", o.photons);
  std::printf("%-12s %-4s %9s %24s %26s %26s %20s\n", "view", "P", "fiducials", "tip distance (mm)", "signed x (mm)",
              "signed y (mm)", "angle (deg)");
  for (const RoadmapViewStudy& v : runRoadmapStudy(ct, frame, o, [](const std::string& m) { log(m); })) {
    const char* name = v.name.c_str();
    if (v.refused) std::printf("%-12s %d of %d images gave no pose (see the log)\n", name, v.refused, o.images);
    if (v.noDlt) std::printf("%-12s %d of %d images gave no DLT (PnP row only)\n", name, v.noDlt, o.images);
    for (int k = 0; k < 2; ++k)
      if (v.tipDistanceMm[k].n)
        std::printf("%-12s %-4s %9.1f %14.2f +- %5.2f %16.2f +- %5.2f %16.2f +- %5.2f %12.2f +- %5.2f\n", name,
                    k == 0 ? "DLT" : "PnP", v.fiducials.mean(), v.tipDistanceMm[k].mean(), v.tipDistanceMm[k].sd(),
                    v.signedXMm[k].mean(), v.signedXMm[k].sd(), v.signedYMm[k].mean(), v.signedYMm[k].sd(),
                    v.angleDeg[k].mean(), v.angleDeg[k].sd());
  }
}

/// Detect + match + DLT + PnP on one 1017^2 frame, the image resident in memory: median and
/// 90th percentile over repeats, with and without a prior (the previous frame's pose).
void poseTiming(const PoseStudyOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const VolumeF ct = patient(o);
  const PoseView v = simulatePoseView(10, 1, 1000, ct, frame, o, o.seed);
  std::printf("pose timing on one 1017x1017 frame (LAO10/CRA1, %s, %g photons), %d repeats, %d threads\n",
              o.anatomy ? "with the torso" : "residual-like", o.photons, std::max(3, o.trials), defaultThreadCount());
  for (bool withPrior : {false, true}) {
    CArmPoseOptions opts;
    if (withPrior)
      opts.priorFGToSource =
          v.poses.FGToSource * makeRigid(Eigen::AngleAxisd(2 * kDeg, Vec3::UnitX()).toRotationMatrix(), Vec3(3, -2, 5));
    std::vector<double> ms, cpu;
    size_t matched = 0;
    for (int r = 0; r < std::max(3, o.trials); ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = processCpuMs(); // every thread's
      const CArmPoseEstimate e = estimateCArmPose(v.lineIntegral, v.camera, frame, opts);
      cpu.push_back(processCpuMs() - c0);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      matched = e.fiducialIds.size();
    }
    std::sort(ms.begin(), ms.end());
    std::sort(cpu.begin(), cpu.end());
    // Wall time is what the goal is about; CPU time (all threads) says how much of it the
    // shared box's load added.
    std::printf("  %-14s wall median %7.2f ms, p90 %7.2f ms, min %7.2f ms; CPU median %7.2f ms; %zu fiducials\n",
                withPrior ? "with prior" : "without prior", ms[ms.size() / 2],
                ms[std::min(ms.size() - 1, ms.size() * 9 / 10)], ms.front(), cpu[cpu.size() / 2], matched);
  }
}

void addExperimentCommand(CLI::App& app) {
  auto o = std::make_shared<PoseStudyOptions>();
  auto* cmd = app.add_subcommand("experiment", "The paper's experiments on simulated images (tables on stdout)");
  cmd->require_subcommand(1);
  auto add = [&](CLI::App* sub) {
    sub->add_option("--photons", o->photons, "Photons per pixel without attenuation")->capture_default_str();
    sub->add_flag("--with-anatomy", o->anatomy,
                  "Put the torso phantom behind the frame (default: residual-like images)");
    sub->add_option("--seed", o->seed, "Seed")->capture_default_str();
    sub->add_option("--trials", o->trials, "Subsets (fiducial-count) or needle poses (roadmap) per view")
        ->capture_default_str();
  };
  auto* fc = cmd->add_subcommand("fiducial-count", "Pose error against the number of fiducials used (paper Fig. 7B)");
  add(fc);
  fc->callback([o] { fiducialCount(*o); });
  auto* rm = cmd->add_subcommand("roadmap", "Virtual augmentation error of 2D navigation (paper Table II)");
  add(rm);
  rm->add_option("--images", o->images, "Images per view, each with its own noise")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  rm->callback([o] { roadmapStudy(*o); });
  auto* pt = cmd->add_subcommand("pose-timing", "Time detect + match + DLT + PnP on a 1017x1017 frame");
  add(pt);
  pt->callback([o] { poseTiming(*o); });
  addRegisteredSubcommands(*cmd, "experiment"); // the registration experiments, in files of their own
}

const CommandRegistration reg{"experiment", &addExperimentCommand};
} // namespace
} // namespace mtfn::cli

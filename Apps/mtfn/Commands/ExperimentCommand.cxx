// mtfn experiment fiducial-count | roadmap: the paper's C-arm pose experiments on
// simulated images, printed as tables (results recorded in Docs/Experiments-Pose.md).
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "IO/CaseIO.h"
#include "Navigation/ToolProjection.h"
#include "Phantom/PhantomGenerator.h"
#include "Pose/CArmPoseEstimator.h"
#include "Pose/PnP.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <random>

namespace mtfn::cli {
namespace {

constexpr double kDeg = M_PI / 180;

struct ExperimentOptions {
  double photons = 2000;
  bool anatomy = false;
  std::uint64_t seed = 1;
  int trials = 20;
  int images = 5; ///< roadmap: noise realisations per view
};

/// One simulated view: the image the detector sees and the true poses. Without anatomy
/// the patient is air: the image is what the decomposition's residual would hold (the
/// frame's fiducials, plates and coils with their quantum noise).
struct View {
  std::string name;
  CArmCamera cam;
  CasePoses poses;
  cv::Mat L;
};

View makeView(const std::string& name, double primary, double secondary, double sid, const VolumeF& ct,
              const FrameDefinition& frame, const ExperimentOptions& o, std::uint64_t seed) {
  View v{name, CArmCamera(1017, 1017, sid, Vec2(0.29, 0.29)), {}, {}};
  CaseScenario s;
  s.primaryDeg = primary;
  s.secondaryDeg = secondary;
  v.poses = makeCasePoses(s, ct.center());
  SimulationOptions so;
  so.photons = o.photons;
  so.seed = seed;
  if (!o.anatomy) so.muAir = 0;
  v.L = simulateFluoro(ct, frame, v.cam, v.poses.patientToSource, v.poses.FGToSource, so).lineIntegral;
  return v;
}

VolumeF patient(const ExperimentOptions& o) {
  if (!o.anatomy) return VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f);
  PhantomGrid g;
  g.size = {183, 140, 200};
  g.spacing = Vec3(1.6, 1.6, 2.0);
  return generateTorsoPhantom(g);
}

struct Stats {
  double sum = 0, sq = 0;
  int n = 0;
  void add(double x) {
    sum += x;
    sq += x * x;
    ++n;
  }
  double mean() const { return n ? sum / n : 0; }
  double sd() const { return n > 1 ? std::sqrt(std::max(0.0, (sq - sum * sum / n) / (n - 1))) : 0; }
};

void fiducialCount(const ExperimentOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const VolumeF ct = patient(o);
  struct Group {
    const char* name;
    int lo, hi;
    bool flat;
  };
  const std::vector<Group> groups = {{"19-17", 17, 19, false}, {"16-14", 14, 16, false}, {"13-11", 11, 13, false},
                                     {"10-8", 8, 10, false},   {"7-6", 6, 7, false},     {"5", 5, 5, false},
                                     {"4", 4, 4, false},       {"5-flat", 5, 5, true},   {"4-flat", 4, 4, true}};
  std::vector<Stats> rot(groups.size()), trans(groups.size()), reproj(groups.size()), fails(groups.size());
  std::mt19937_64 rng(o.seed);
  int views = 0;
  for (double primary = -30; primary <= 30; primary += 10)
    for (double secondary : {-10.0, 0.0, 10.0}) {
      const View v = makeView("", primary, secondary, 1000, ct, frame, o, rng());
      CArmPoseEstimate e;
      try {
        e = estimateCArmPose(v.L, v.cam, frame);
      } catch (const ProcessingError& err) {
        log("view " + std::to_string(int(primary)) + "/" + std::to_string(int(secondary)) + ": " + err.what());
        continue;
      }
      ++views;
      std::vector<Vec3> X;
      std::vector<Fiducial::Layer> layer;
      for (int id : e.fiducialIds)
        for (const auto& f : frame.fiducials)
          if (f.id == id) {
            X.push_back(f.center);
            layer.push_back(f.layer);
          }
      for (size_t g = 0; g < groups.size(); ++g) {
        for (int t = 0; t < o.trials; ++t) {
          const int n = std::uniform_int_distribution<int>(groups[g].lo, groups[g].hi)(rng);
          std::vector<int> idx;
          const Fiducial::Layer want = std::bernoulli_distribution(0.5)(rng) ? Fiducial::Layer::Top : Fiducial::Layer::Bottom;
          for (size_t k = 0; k < X.size(); ++k)
            if (!groups[g].flat || layer[k] == want) idx.push_back(static_cast<int>(k));
          if (static_cast<int>(idx.size()) < n) continue;
          std::shuffle(idx.begin(), idx.end(), rng);
          idx.resize(n);
          std::vector<Vec2> uv;
          std::vector<Vec3> Xs;
          for (int k : idx) {
            uv.push_back(e.uv[k]);
            Xs.push_back(X[k]);
          }
          try {
            const PnPResult p = solvePnP(uv, Xs, v.cam);
            const Mat4 err = p.XToSource * invertRigid(v.poses.FGToSource);
            rot[g].add(rotationAngle(err.topLeftCorner<3, 3>()) / kDeg);
            const Vec3 c(0, 0, 20);
            trans[g].add((transformPoint(p.XToSource, c) - transformPoint(v.poses.FGToSource, c)).norm());
            double sq = 0; // reprojection over every matched fiducial, with the subset's pose
            for (size_t k = 0; k < X.size(); ++k) sq += (v.cam.project(p.XToSource, X[k]) - e.uv[k]).squaredNorm();
            reproj[g].add(std::sqrt(sq / X.size()));
          } catch (const ProcessingError&) {
            fails[g].add(1);
          }
        }
      }
    }
  std::printf("fiducial-count study: %d views (LAO/RAO -30..30 x CRA/CAU -10..10), %d subsets per group and view, %s, "
              "%g photons\n",
              views, o.trials, o.anatomy ? "with the torso" : "residual-like images (frame only)", o.photons);
  std::printf("%-8s %6s %18s %22s %16s %6s\n", "group", "poses", "rotation err (deg)", "translation err (mm)",
              "reproj RMS (px)", "fails");
  for (size_t g = 0; g < groups.size(); ++g)
    std::printf("%-8s %6d %9.3f +- %5.3f %12.2f +- %6.2f %8.2f +- %5.2f %6d\n", groups[g].name, rot[g].n, rot[g].mean(),
                rot[g].sd(), trans[g].mean(), trans[g].sd(), reproj[g].mean(), reproj[g].sd(), fails[g].n);
}

void roadmapStudy(const ExperimentOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const VolumeF ct = patient(o);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> N;
  std::uniform_real_distribution<double> U(-1, 1);
  const Mat4 trackerToFG = makeRigid(Eigen::AngleAxisd(0.4, Vec3(0.2, 0.3, 1).normalized()).toRotationMatrix(),
                                     Vec3(40, -25, 120));
  const Mat4 fgToTracker = invertRigid(trackerToFG);
  std::printf("virtual augmentation (2D navigation): %d images per view (own quantum noise), %d needle poses each "
              "(tip and a point 50 mm up its shaft), tracker noise 0.1 mm per axis, %s, %g photons\n",
              o.images, o.trials, o.anatomy ? "with the torso" : "residual-like images (frame only)", o.photons);
  std::printf("%-12s %-4s %9s %24s %26s %26s %20s\n", "view", "P", "fiducials", "tip distance (mm)", "signed x (mm)",
              "signed y (mm)", "angle (deg)");
  for (auto [name, primary, secondary] : {std::tuple{"AP", 0.0, 0.0}, {"LAO10/CRA1", 10.0, 1.0}, {"RAO10/CAU1", -10.0, -1.0}}) {
    // Both projections on the same needle poses: the DLT's P (the paper's 2D navigation) and
    // K [R|t] of the PnP pose with the nominal K (the 3D navigation's pose).
    Stats dist[2], sx[2], sy[2], ang[2], fiducials;
    int refused = 0, noDlt = 0;
    for (int image = 0; image < o.images; ++image) {
      const View v = makeView(name, primary, secondary, 1000, ct, frame, o, rng());
      CArmPoseEstimate e;
      try {
        e = estimateCArmPose(v.L, v.cam, frame);
      } catch (const ProcessingError& err) {
        log(std::string(name) + " image " + std::to_string(image) + ": no pose: " + err.what());
        ++refused;
        continue;
      }
      fiducials.add(static_cast<double>(e.fiducialIds.size()));
      if (!e.dlt) ++noDlt; // (< 6 pairs or one layer): no DLT row for this image
      const Mat34 Ptrue = v.cam.projectionMatrix(v.poses.FGToSource);
      const Mat34 P[2] = {e.dlt ? e.dlt->P : Mat34::Zero(), v.cam.projectionMatrix(e.FGToSource)};
      for (int t = 0; t < o.trials; ++t) {
        // A needle above the frame, where the patient lies: tip 40-140 mm up, within +-40 mm.
        const Vec3 tipFG(40 * U(rng), 40 * U(rng), 90 + 50 * U(rng));
        const Vec3 dir = Vec3(0.5 * U(rng), 0.5 * U(rng), 1).normalized();
        const Vec3 shaftFG = tipFG + 50 * dir;
        // Tracked positions (MT) with noise, mapped through the calibration.
        const Vec3 tipMT = transformPoint(fgToTracker, tipFG) + 0.1 * Vec3(N(rng), N(rng), N(rng));
        const Vec3 shaftMT = transformPoint(fgToTracker, shaftFG) + 0.1 * Vec3(N(rng), N(rng), N(rng));
        const ProjectedTool truth = projectTool(Ptrue, Mat4::Identity(), Mat4::Identity(), tipFG, shaftFG);
        for (int k = e.dlt ? 0 : 1; k < 2; ++k) {
          const ProjectedTool est = projectTool(P[k], trackerToFG, Mat4::Identity(), tipMT, shaftMT);
          const RoadmapError r = roadmapError(est, truth, v.cam.pixelSpacing());
          dist[k].add(r.tipDistanceMm);
          sx[k].add(r.signedTipMm.x());
          sy[k].add(r.signedTipMm.y());
          ang[k].add(r.angleDeg);
        }
      }
    }
    if (refused) std::printf("%-12s %d of %d images gave no pose (see the log)\n", name, refused, o.images);
    if (noDlt) std::printf("%-12s %d of %d images gave no DLT (PnP row only)\n", name, noDlt, o.images);
    for (int k = 0; k < 2; ++k)
      if (dist[k].n)
        std::printf("%-12s %-4s %9.1f %14.2f +- %5.2f %16.2f +- %5.2f %16.2f +- %5.2f %12.2f +- %5.2f\n", name,
                    k == 0 ? "DLT" : "PnP", fiducials.mean(), dist[k].mean(), dist[k].sd(), sx[k].mean(), sx[k].sd(),
                    sy[k].mean(), sy[k].sd(), ang[k].mean(), ang[k].sd());
  }
}

/// Detect + match + DLT + PnP on one 1017^2 frame, the image resident in memory: median and
/// 90th percentile over repeats, with and without a prior (the previous frame's pose).
void poseTiming(const ExperimentOptions& o) {
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  const VolumeF ct = patient(o);
  const View v = makeView("AP", 10, 1, 1000, ct, frame, o, o.seed);
  std::printf("pose timing on one 1017x1017 frame (LAO10/CRA1, %s, %g photons), %d repeats, %d threads\n",
              o.anatomy ? "with the torso" : "residual-like", o.photons, std::max(3, o.trials), defaultThreadCount());
  for (bool withPrior : {false, true}) {
    CArmPoseOptions opts;
    if (withPrior) opts.priorFGToSource = v.poses.FGToSource * makeRigid(Eigen::AngleAxisd(2 * kDeg, Vec3::UnitX()).toRotationMatrix(), Vec3(3, -2, 5));
    std::vector<double> ms, cpu;
    size_t matched = 0;
    for (int r = 0; r < std::max(3, o.trials); ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = processCpuMs(); // every thread's
      const CArmPoseEstimate e = estimateCArmPose(v.L, v.cam, frame, opts);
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
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("experiment", "The paper's experiments on simulated images (tables on stdout)");
  cmd->require_subcommand(1);
  auto add = [&](CLI::App* sub) {
    sub->add_option("--photons", o->photons, "Photons per pixel without attenuation")->capture_default_str();
    sub->add_flag("--with-anatomy", o->anatomy, "Put the torso phantom behind the frame (default: residual-like images)");
    sub->add_option("--seed", o->seed, "Seed")->capture_default_str();
    sub->add_option("--trials", o->trials, "Subsets (fiducial-count) or needle poses (roadmap) per view")->capture_default_str();
  };
  auto* fc = cmd->add_subcommand("fiducial-count", "Pose error against the number of fiducials used (paper Fig. 7B)");
  add(fc);
  fc->callback([o] { fiducialCount(*o); });
  auto* rm = cmd->add_subcommand("roadmap", "Virtual augmentation error of 2D navigation (paper Table II)");
  add(rm);
  rm->add_option("--images", o->images, "Images per view, each with its own noise")->capture_default_str()->check(CLI::PositiveNumber);
  rm->callback([o] { roadmapStudy(*o); });
  auto* pt = cmd->add_subcommand("pose-timing", "Time detect + match + DLT + PnP on a 1017x1017 frame");
  add(pt);
  pt->callback([o] { poseTiming(*o); });
  addRegisteredSubcommands(*cmd, "experiment"); // the registration experiments, in files of their own
}

const CommandRegistration reg{"experiment", &addExperimentCommand};
} // namespace
} // namespace mtfn::cli

#include "Evaluation/PoseStudy.h"

#include "Core/Error.h"
#include "Navigation/ToolProjection.h"
#include "Pose/CArmPoseEstimator.h"
#include "Pose/PnP.h"
#include "Simulation/FluoroSimulator.h"

#include <tuple>

namespace mtfn {
namespace {
constexpr double kDeg = M_PI / 180;
} // namespace

PoseView simulatePoseView(double primary, double secondary, double sid, const VolumeF& ct, const FrameDefinition& frame,
                          const PoseStudyOptions& o, std::uint64_t seed) {
  PoseView v{CArmCamera(1017, 1017, sid, Vec2(0.29, 0.29)), {}, {}};
  CaseScenario s;
  s.primaryDeg = primary;
  s.secondaryDeg = secondary;
  v.poses = makeCasePoses(s, ct.center());
  SimulationOptions so;
  so.photons = o.photons;
  so.seed = seed;
  if (!o.anatomy) so.muAir = 0;
  v.lineIntegral = simulateFluoro(ct, frame, v.camera, v.poses.patientToSource, v.poses.FGToSource, so).lineIntegral;
  return v;
}

std::vector<FiducialCountGroup> fiducialCountGroups() {
  std::vector<FiducialCountGroup> groups;
  for (auto [name, lo, hi, flat] : {std::tuple{"19-17", 17, 19, false},
                                    {"16-14", 14, 16, false},
                                    {"13-11", 11, 13, false},
                                    {"10-8", 8, 10, false},
                                    {"7-6", 6, 7, false},
                                    {"5", 5, 5, false},
                                    {"4", 4, 4, false},
                                    {"5-flat", 5, 5, true},
                                    {"4-flat", 4, 4, true}}) {
    FiducialCountGroup g;
    g.name = name;
    g.lo = lo;
    g.hi = hi;
    g.flat = flat;
    groups.push_back(g);
  }
  return groups;
}

void addFiducialSubsetTrials(const std::vector<int>& ids, const std::vector<Vec2>& uvAll, const FrameDefinition& frame,
                             const CArmCamera& cam, const Mat4& trueFGToSource, int trials, std::mt19937_64& rng,
                             std::vector<FiducialCountGroup>& groups) {
  std::vector<Vec3> X;
  std::vector<Fiducial::Layer> layer;
  for (int id : ids)
    for (const auto& f : frame.fiducials)
      if (f.id == id) {
        X.push_back(f.center);
        layer.push_back(f.layer);
      }
  for (FiducialCountGroup& group : groups) {
    for (int t = 0; t < trials; ++t) {
      const int n = std::uniform_int_distribution<int>(group.lo, group.hi)(rng);
      std::vector<int> idx;
      const Fiducial::Layer want =
          std::bernoulli_distribution(0.5)(rng) ? Fiducial::Layer::Top : Fiducial::Layer::Bottom;
      for (size_t k = 0; k < X.size(); ++k)
        if (!group.flat || layer[k] == want) idx.push_back(static_cast<int>(k));
      if (static_cast<int>(idx.size()) < n) continue;
      std::shuffle(idx.begin(), idx.end(), rng);
      idx.resize(n);
      std::vector<Vec2> uv;
      std::vector<Vec3> Xs;
      for (int k : idx) {
        uv.push_back(uvAll[k]);
        Xs.push_back(X[k]);
      }
      try {
        const PnPResult p = solvePnP(uv, Xs, cam);
        const Mat4 err = p.XToSource * invertRigid(trueFGToSource);
        group.rotationDeg.add(rotationAngle(err.topLeftCorner<3, 3>()) / kDeg);
        const Vec3 c(0, 0, 20);
        group.translationMm.add((transformPoint(p.XToSource, c) - transformPoint(trueFGToSource, c)).norm());
        double sq = 0; // reprojection over every matched fiducial, with the subset's pose
        for (size_t k = 0; k < X.size(); ++k) sq += (cam.project(p.XToSource, X[k]) - uvAll[k]).squaredNorm();
        group.reprojectionPx.add(std::sqrt(sq / X.size()));
      } catch (const ProcessingError&) { group.failures.add(1); }
    }
  }
}

FiducialCountStudy runFiducialCountStudy(const VolumeF& ct, const FrameDefinition& frame, const PoseStudyOptions& o,
                                         const std::function<void(const std::string&)>& log) {
  FiducialCountStudy study;
  study.groups = fiducialCountGroups();
  std::mt19937_64 rng(o.seed);
  for (double primary = -30; primary <= 30; primary += 10)
    for (double secondary : {-10.0, 0.0, 10.0}) {
      const PoseView v = simulatePoseView(primary, secondary, 1000, ct, frame, o, rng());
      CArmPoseEstimate e;
      try {
        e = estimateCArmPose(v.lineIntegral, v.camera, frame);
      } catch (const ProcessingError& err) {
        if (log) log("view " + std::to_string(int(primary)) + "/" + std::to_string(int(secondary)) + ": " + err.what());
        continue;
      }
      ++study.views;
      addFiducialSubsetTrials(e.fiducialIds, e.uv, frame, v.camera, v.poses.FGToSource, o.trials, rng, study.groups);
    }
  return study;
}

std::vector<RoadmapViewStudy> runRoadmapStudy(const VolumeF& ct, const FrameDefinition& frame,
                                              const PoseStudyOptions& o,
                                              const std::function<void(const std::string&)>& log) {
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> N;
  std::uniform_real_distribution<double> U(-1, 1);
  const Mat4 trackerToFG =
      makeRigid(Eigen::AngleAxisd(0.4, Vec3(0.2, 0.3, 1).normalized()).toRotationMatrix(), Vec3(40, -25, 120));
  const Mat4 fgToTracker = invertRigid(trackerToFG);
  std::vector<RoadmapViewStudy> views;
  for (auto [name, primary, secondary] :
       {std::tuple{"AP", 0.0, 0.0}, {"LAO10/CRA1", 10.0, 1.0}, {"RAO10/CAU1", -10.0, -1.0}}) {
    RoadmapViewStudy s;
    s.name = name;
    for (int image = 0; image < o.images; ++image) {
      const PoseView v = simulatePoseView(primary, secondary, 1000, ct, frame, o, rng());
      CArmPoseEstimate e;
      try {
        e = estimateCArmPose(v.lineIntegral, v.camera, frame);
      } catch (const ProcessingError& err) {
        if (log) log(std::string(name) + " image " + std::to_string(image) + ": no pose: " + err.what());
        ++s.refused;
        continue;
      }
      s.fiducials.add(static_cast<double>(e.fiducialIds.size()));
      if (!e.dlt) ++s.noDlt; // (< 6 pairs or one layer): no DLT row for this image
      const Mat34 Ptrue = v.camera.projectionMatrix(v.poses.FGToSource);
      const Mat34 P[2] = {e.dlt ? e.dlt->P : Mat34::Zero(), v.camera.projectionMatrix(e.FGToSource)};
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
          const RoadmapError r = roadmapError(est, truth, v.camera.pixelSpacing());
          s.tipDistanceMm[k].add(r.tipDistanceMm);
          s.signedXMm[k].add(r.signedTipMm.x());
          s.signedYMm[k].add(r.signedTipMm.y());
          s.angleDeg[k].add(r.angleDeg);
        }
      }
    }
    views.push_back(s);
  }
  return views;
}

} // namespace mtfn

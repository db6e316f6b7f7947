#include "Evaluation/PoseRobustness.h"

#include "Core/Error.h"
#include "Pose/CArmPoseEstimator.h"
#include "Pose/FrameLayoutGenerator.h"
#include "Simulation/CaseScenario.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>

namespace mtfn {

std::string PoseRobustnessCase::key() const {
  return "L" + std::to_string(layout) + "V" + std::to_string(view) + "s" + std::to_string(seed);
}

std::vector<PoseRobustnessCase> poseRobustnessDesign(const PoseRobustnessOptions& o) {
  if (o.layouts < 1 || o.viewsPerLayout < 1) throw InputError("pose-robustness: need >= 1 layout and >= 1 view");
  std::vector<PoseRobustnessCase> cases;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 1);
  for (int l = 0; l < o.layouts; ++l) {
    const double diameter = 2 + 4 * U(rng);
    for (int v = 0; v < o.viewsPerLayout; ++v) {
      PoseRobustnessCase c;
      c.layout = l;
      c.view = v;
      c.primaryDeg = 60 * U(rng) - 30;
      c.secondaryDeg = 60 * U(rng) - 30;
      c.sid = 900 + 350 * U(rng);
      c.sod = (0.55 + 0.1 * U(rng)) * c.sid;
      c.fgDepth = 140 + 40 * U(rng);
      const double r = 50 * std::sqrt(U(rng)), a = 2 * M_PI * U(rng);
      c.principalOffsetPx = Vec2(r * std::cos(a), r * std::sin(a));
      c.detector = U(rng) < 0.5 ? 0 : 1;
      c.sphereDiameter = diameter;
      const int n = l * o.viewsPerLayout + v;
      c.mirrored = o.mirroredEvery > 0 && n % o.mirroredEvery == o.mirroredEvery - 1;
      c.distractorBeads = int(std::floor((o.maxDistractorBeads + 1) * U(rng)));
      if (o.variations) {
        c.variations = randomImagingVariations(rng);
        // Needles, ECG electrodes and stent wires in the image (the beads above are 3D).
        const int others = int(std::floor((o.maxOtherDistractors + 1) * U(rng)));
        const CArmCamera cam =
            c.detector ? CArmCamera(1240, 960, c.sid, Vec2(0.2, 0.2)) : CArmCamera(1017, 1017, c.sid, Vec2(0.29, 0.29));
        for (int k = 0; k < others; ++k) {
          const auto kind = static_cast<Distractor::Kind>(std::min(2, int(3 * U(rng))));
          for (const Distractor& d : randomDistractors(rng, kind, 1, cam)) c.variations.distractors.push_back(d);
        }
      }
      c.seed = o.seed * 1000003ull + std::uint64_t(n);
      cases.push_back(c);
    }
  }
  return cases;
}

FrameDefinition poseRobustnessLayout(const PoseRobustnessOptions& o, int layout, double diameter,
                                     const FrameDefinition& like) {
  FrameLayoutSpec spec;
  spec.diameter = diameter;
  spec.minSpacing = std::max(13.0, 3 * diameter); // blobs of one plane apart at any magnification
  spec.minCrossSpacing = std::max(8.0, 2 * diameter);
  spec.counts = layout % 2 ? std::vector<int>{9, 8} : std::vector<int>{10, 9};
  FrameCheckOptions check;
  check.stepDeg = 20;
  FrameCheckReport report;
  return proposeFrameLayout(spec, like, o.seed * 7919ull + std::uint64_t(layout), check, report);
}

PoseRobustnessRow runPoseRobustnessCase(const PoseRobustnessCase& c, const FrameDefinition& frame,
                                        const VolumeF& patient, const PoseRobustnessOptions& o) {
  PoseRobustnessRow row;
  row.key = c.key();
  row.c = c;
  const int W = c.detector ? 1240 : 1017, H = c.detector ? 960 : 1017;
  const double s = c.detector ? 0.2 : 0.29;
  const CArmCamera cam(W, H, c.sid, Vec2(s, s), Vec2(0.5 * (W - 1), 0.5 * (H - 1)) + c.principalOffsetPx);
  CaseScenario sc;
  sc.primaryDeg = c.primaryDeg;
  sc.secondaryDeg = c.secondaryDeg;
  sc.sod = c.sod;
  sc.fgDepth = c.fgDepth;
  const CasePoses poses = makeCasePoses(sc, patient.center());
  SimulationOptions so;
  so.photons = o.photons;
  so.seed = c.seed;
  so.threads = o.threads;
  FrameDefinition rendered = frame;
  std::mt19937_64 beads(c.seed ^ 0xB5AD4ECEDA1CE2A9ull);
  std::uniform_real_distribution<double> U(0, 1);
  for (int b = 0; b < c.distractorBeads; ++b) {
    Fiducial bead;
    bead.id = 1000 + b;
    bead.diameter = 1 + 5 * U(beads);
    const double r = 60 * std::sqrt(U(beads)), a = 2 * M_PI * U(beads);
    bead.center = Vec3(r * std::cos(a), r * std::sin(a), 60 + 90 * U(beads));
    rendered.fiducials.push_back(bead);
  }
  cv::Mat L = simulateVariedFluoro(patient, rendered, cam, poses.patientToSource, poses.FGToSource, so, c.variations)
                  .lineIntegral;
  if (c.mirrored) cv::flip(L, L, 1);

  // The truth: spheres wholly inside the image whose blobs touch no other.
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  const auto& F = frame.fiducials;
  std::vector<Vec2> uv(F.size());
  std::vector<double> d(F.size());
  for (size_t k = 0; k < F.size(); ++k) {
    const Vec3 x = transformPoint(poses.FGToSource, F[k].center);
    uv[k] = cam.project(x);
    d[k] = F[k].diameter * f / x.z();
  }
  for (size_t k = 0; k < F.size(); ++k) {
    const double r = 0.5 * d[k];
    bool ok = uv[k].x() >= r && uv[k].y() >= r && uv[k].x() <= W - 1 - r && uv[k].y() <= H - 1 - r;
    for (size_t j = 0; j < F.size() && ok; ++j)
      if (j != k && (uv[j] - uv[k]).norm() < 0.5 * (d[j] + d[k])) ok = false;
    row.inView += ok;
  }

  CArmPoseOptions po;
  po.threads = o.threads;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const CArmPoseEstimate e = tryEstimateCArmPose(L, cam, frame, po);
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.detected = int(e.detections.size());
    row.report = e.report;
    if (!e.posed()) {
      row.status = e.mirrored ? "mirrored" : "refused";
      row.reason = e.refusal;
      return row;
    }
    row.matched = int(e.fiducialIds.size());
    for (size_t n = 0; n < e.fiducialIds.size(); ++n) {
      size_t k = 0;
      while (k < F.size() && F[k].id != e.fiducialIds[n]) ++k;
      // Right: within a quarter diameter of that id's true projection (of the mirrored image, if so).
      Vec2 truth = uv[k];
      if (c.mirrored) truth.x() = W - 1 - truth.x();
      ((e.uv[n] - truth).norm() < 0.25 * d[k] ? row.correct : row.wrong)++;
    }
    const Mat4 err = e.FGToSource * invertRigid(poses.FGToSource);
    row.rotationErrorDeg = rotationAngle(err.topLeftCorner<3, 3>()) * 180 / M_PI;
    Vec3 centre = Vec3::Zero();
    for (const auto& fid : F) centre += fid.center;
    centre /= double(F.size());
    row.translationErrorMm = (transformPoint(e.FGToSource, centre) - transformPoint(poses.FGToSource, centre)).norm();
    row.status = e.flags.empty() ? "ok" : "flagged";
    for (const auto& n : e.notes) row.reason += (row.reason.empty() ? "" : "; ") + n;
  } catch (const ProcessingError& err) {
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.status = "failed";
    row.reason = err.what();
  }
  return row;
}

std::string poseRobustnessCsvHeader() {
  return "key,layout,view,primary_deg,secondary_deg,sid_mm,sod_mm,fg_depth_mm,pp_du_px,pp_dv_px,detector,"
         "sphere_mm,material,coil_family,coil_width_mm,coil_line_integral,coil_z_mm,scatter,mtf_px,mirrored,beads,"
         "others,"
         "status,in_view,detected,matched,correct,wrong,rotation_deg,translation_mm,seconds,expected_in_view,"
         "rejected_gate,rejected_size,rejected_reprojection,rejected_taken,reason";
}

std::string poseRobustnessCsvLine(const PoseRobustnessRow& r) {
  static const char* families[] = {"loops", "grid", "spiral"};
  const PoseRobustnessCase& c = r.c;
  std::ostringstream s;
  s << std::setprecision(6) << r.key << ',' << c.layout << ',' << c.view << ',' << c.primaryDeg << ',' << c.secondaryDeg
    << ',' << c.sid << ',' << c.sod << ',' << c.fgDepth << ',' << c.principalOffsetPx.x() << ','
    << c.principalOffsetPx.y() << ',' << (c.detector ? "1240x960@0.2" : "1017x1017@0.29") << ',' << c.sphereDiameter
    << ',' << sphereMaterialName(c.variations.sphereMaterial) << ','
    << (c.variations.coils ? families[int(c.variations.coils->family)] : "frame") << ','
    << (c.variations.coils ? c.variations.coils->traceWidthMm : 0) << ','
    << (c.variations.coils ? c.variations.coils->lineIntegral : 0) << ','
    << (c.variations.coils ? c.variations.coils->planeZ : 0) << ',' << c.variations.scatterFraction << ','
    << c.variations.mtfSigmaPx << ',' << c.mirrored << ',' << c.distractorBeads << ','
    << c.variations.distractors.size() << ',' << r.status << ',' << r.inView << ',' << r.detected << ',' << r.matched
    << ',' << r.correct << ',' << r.wrong << ',' << r.rotationErrorDeg << ',' << r.translationErrorMm << ','
    << r.seconds << ',' << r.report.expectedInView << ',' << r.report.count(FiducialMatchReport::Rejection::Gate) << ','
    << r.report.count(FiducialMatchReport::Rejection::Size) << ','
    << r.report.count(FiducialMatchReport::Rejection::Reprojection) << ','
    << r.report.count(FiducialMatchReport::Rejection::Taken) << ",\"";
  for (char ch : r.reason) s << (ch == '"' ? '\'' : ch == '\n' ? ' ' : ch);
  s << '"';
  return s.str();
}

} // namespace mtfn

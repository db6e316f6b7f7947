#include "SessionSimulation.h"

#include "CaseSimulation.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/PlusSequenceImages.h"
#include "IO/VolumeIO.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

namespace mtfn::cli {

namespace fs = std::filesystem;

Mat4 simulatedTrackerToFG() { return makeRigid(rotationFromEulerXYZ(Vec3(0, 0, 12 * M_PI / 180)), Vec3(15, -40, -65)); }

namespace {

/// A needle frame with its origin at the tip and +z pointing from the tip back to the entry
/// (Plus tools point along -z of their sensor frame; NeedleTipToNeedle is the identity).
Mat3 needleOrientation(const Vec3& direction) {
  const Vec3 z = -direction.normalized();
  const Vec3 helper = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 y = z.cross(helper).normalized();
  Mat3 R;
  R.col(0) = y.cross(z);
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

/// The tracker calibration as done in the room: the stylus tip on each pyramid sphere
/// (tracker coordinates, with the digitiser's noise), paired with the spheres' FG positions
/// (located in the pyramid CT when given), fitted by calibrateTracker and written as
/// mtfn-calibration/1. The true placement only makes the stylus points.
TrackerCalibrationResult simulateTrackerCalibration(const SessionRequest& r, const Mat4& trueTrackerToFG,
                                                    const std::string& tipsPath, const std::string& outPath) {
  if (r.pyramid.spheres.size() < 4) throw InputError("simulate-session: the pyramid has fewer than 4 spheres");
  std::vector<PyramidDefinition::Sphere> spheres = r.pyramid.spheres;
  std::sort(spheres.begin(), spheres.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  PyramidInFG pyr;
  if (!r.pyramidCtPath.empty()) {
    VolumeF pct;
    {
      ScopedTimer t("read the pyramid CT " + r.pyramidCtPath);
      pct = readVolume(r.pyramidCtPath);
    }
    ScopedTimer t("located the frame and the pyramid spheres in the CT");
    pyr = locatePyramidInFG(pct, r.frame, r.pyramid);
  } else {
    for (const auto& s : spheres) {
      pyr.ids.push_back(s.id);
      pyr.centersFG.push_back(s.center);
      pyr.found.push_back(true);
    }
  }
  const Mat4 fgToTracker = invertRigid(trueTrackerToFG);
  std::mt19937_64 rng(r.seed * 7919 + 13);
  std::normal_distribution<double> noise(0.0, r.digitiserNoiseMm);
  std::vector<Vec3> stylus;
  for (const auto& s : spheres)
    stylus.push_back(transformPoint(fgToTracker, s.center) + Vec3(noise(rng), noise(rng), noise(rng)));
  writeTargets(stylus, tipsPath);
  std::vector<Vec3> mt, fg;
  std::vector<int> ids;
  pairWithSpheres(stylus, pyr, mt, fg, ids);
  TrackerCalibrationResult cal = calibrateTracker(mt, fg, ids);
  TrackerCalibrationRecord rec;
  rec.trackerToFG = cal.trackerToFG;
  rec.date = utcNowIso8601();
  rec.inputs["points"] = fs::absolute(tipsPath).string();
  if (!r.pyramidCtPath.empty()) rec.inputs["ct"] = fs::absolute(r.pyramidCtPath).string();
  rec.inputs["frame"] = r.framePath;
  rec.freMm = cal.fit.freMm;
  rec.treLooMm = cal.fit.treLeaveOneOutRmsMm;
  rec.scale = cal.fit.scale;
  rec.flags = cal.flags;
  for (size_t k = 0; k < ids.size(); ++k)
    rec.points.push_back({ids[k], mt[k], fg[k], cal.fit.residualsMm[k], cal.fit.treLeaveOneOutMm[k]});
  writeTrackerCalibration(rec, outPath);
  return cal;
}

} // namespace

SessionSummary simulateSession(const SessionRequest& o, const VolumeF& ct) {
  if (!(o.duration > 0) || !(o.trackerRate > 0) || !(o.monitorFps > 0))
    throw InputError("duration and rates must be positive");
  if (o.monitorFps > o.trackerRate)
    throw InputError("--monitor-fps must not exceed --tracker-rate (one image per tracker frame at most)");
  if (o.shots.empty()) throw InputError("--shots: at least one X-ray shot");
  for (double t : o.shots)
    if (t < 0 || t >= o.duration)
      throw InputError("--shots: " + std::to_string(t) + " s is outside the session's 0 .. " +
                       std::to_string(o.duration) + " s");
  if (!std::is_sorted(o.shots.begin(), o.shots.end())) throw InputError("--shots must be in ascending order");
  if (!o.shotPrimary.empty() && o.shotPrimary.size() != o.shots.size())
    throw InputError("--shot-primary needs one angle per shot");
  if (!(o.digitiserNoiseMm >= 0)) throw InputError("--digitiser-noise must not be negative");
  const double insertEnd = o.insertEnd < 0 ? o.duration - 1 : o.insertEnd;
  if (!(insertEnd > o.insertStart)) throw InputError("--insert-end must come after --insert-start");
  const fs::path out(o.outDir);
  fs::create_directories(out);
  const Vec3 target = o.target.value_or(ct.center());
  const Vec3 entry = o.entry.value_or(target + Vec3(30, -60, 20));
  if ((target - entry).norm() < 1) throw InputError("--entry and --target are the same point");

  SessionSummary sum;
  sum.entry = entry;
  sum.target = target;
  sum.monitorGamma = kSessionMonitorGamma;

  // The shots: one evaluation case folder each (C-arm pose, truth, fluoro counts).
  struct Shot {
    double time;
    std::string dir;
    cv::Mat monitor;
    Mat4 FGToSource, patientToSource;
    double primary;
  };
  std::vector<Shot> shots;
  Mat4 patientToFG = Mat4::Identity();
  CArmSpec monitorCArm;
  for (size_t k = 0; k < o.shots.size(); ++k) {
    if (k == 0 && !o.firstShotCase.empty()) {
      const std::string dir = o.firstShotCase;
      const CArmSpec c = readCArm(dir + "/carm.json");
      if (c.width != o.size || c.height != o.size || std::abs(c.pixelSpacing.x() - o.pixelSpacing) > 1e-9 ||
          std::abs(c.sid - o.sid) > 1e-9 || c.intensity != CArmSpec::Intensity::Display || !c.i0)
        throw InputError(dir + ": the first shot's case must be a " + std::to_string(o.size) + " px, " +
                         std::to_string(o.pixelSpacing) + " mm, SID " + std::to_string(o.sid) +
                         " mm display-domain case (fluoro.png counts)");
      const CaseTruth truth = readTruth(dir + "/truth.json");
      patientToFG = invertRigid(truth.FGToSource) * truth.PatientToSource;
      monitorCArm = c;
      sum.init = (out / "init.json").string();
      writeInitPose(readInitPose(dir + "/init.json"), sum.init);
      const double primary = c.angles ? c.angles->primary : 0;
      sum.fiducialsInView.push_back(-1);
      sum.shotPrimary.push_back(primary);
      const cv::Mat counts = readImage(dir + "/fluoro.png");
      cv::Mat fraction, monitor;
      cv::pow(counts * (1.0 / *c.i0), kSessionMonitorGamma, fraction);
      fraction.convertTo(monitor, CV_8U, 255.0);
      shots.push_back(
          {o.shots[k], fs::absolute(dir).string(), monitor, truth.FGToSource, truth.PatientToSource, primary});
      continue;
    }
    CaseRequest r;
    r.ctPath = o.ctPath;
    r.outDir = (out / ("shot_" + std::to_string(k))).string();
    r.frame = o.frame;
    r.scenario.primaryDeg = o.shotPrimary.empty() ? o.primary + double(k) * o.shotStep : o.shotPrimary[k];
    r.scenario.secondaryDeg = o.secondary;
    r.scenario.sod = o.sod;
    r.scenario.seed = o.seed + k;
    r.width = r.height = o.size;
    r.pixelSpacing = o.pixelSpacing;
    r.sid = o.sid;
    r.simulation.photons = o.photons;
    r.simulation.seed = o.seed + 100 * k;
    r.simulation.threads = o.threads;
    r.targets = {target};
    const CaseSummary cs = simulateCaseFolder(r, ct);
    sum.fiducialsInView.push_back(cs.fiducialsInView);
    sum.shotPrimary.push_back(r.scenario.primaryDeg);
    const CaseTruth truth = readTruth(r.outDir + "/truth.json");
    const Mat4 p2fg = invertRigid(truth.FGToSource) * truth.PatientToSource;
    if (k == 0) {
      patientToFG = p2fg;
      monitorCArm = readCArm(r.outDir + "/carm.json");
      // The registration starts where a user would start it: the first shot's init.json
      // (the truth perturbed by 5 mm / 3 degrees about the CT centre).
      sum.init = (out / "init.json").string();
      writeInitPose(readInitPose(r.outDir + "/init.json"), sum.init);
    }
    // What the monitor shows: the transmitted fraction through a display gamma, 255 for no
    // attenuation, v = 255 (counts / photons)^gamma, so line integral = -ln(v / 255) / gamma
    // (a linear display would leave a torso nearly black).
    const cv::Mat counts = readImage(r.outDir + "/fluoro.png");
    cv::Mat fraction, monitor;
    cv::pow(counts * (1.0 / o.photons), kSessionMonitorGamma, fraction);
    fraction.convertTo(monitor, CV_8U, 255.0);
    shots.push_back({o.shots[k], r.outDir, monitor, truth.FGToSource, truth.PatientToSource, r.scenario.primaryDeg});
  }

  // The navigation inputs: the monitor's geometry (the fluoro region is the whole frame; no
  // angles, they change per shot), the frame, the CT link, the calibration.
  monitorCArm.angles.reset();
  monitorCArm.intensity = CArmSpec::Intensity::Display;
  monitorCArm.polarity = CArmSpec::Polarity::AttenuatingDark;
  monitorCArm.i0 = 255;
  sum.carm = (out / "carm.json").string();
  writeCArm(monitorCArm, sum.carm);
  sum.frame = (out / "frame.json").string();
  writeFrame(o.frame, sum.frame);
  linkCaseCT(o.ctPath, out.string());
  sum.ct = findCaseCT(out.string());
  const Mat4 trackerToFG = simulatedTrackerToFG();
  sum.trueTrackerToFG = trackerToFG;
  sum.tips = (out / "pyramid_tips.csv").string();
  sum.calibration = (out / "TrackerToFG.json").string();
  {
    ScopedTimer t("tracker calibration on the pyramid's " + std::to_string(o.pyramid.spheres.size()) + " spheres");
    sum.calibrationFit = simulateTrackerCalibration(o, trackerToFG, sum.tips, sum.calibration);
  }
  {
    const Vec3 atTarget = transformPoint(invertRigid(trackerToFG) * patientToFG, target); // tracker mm
    sum.calibrationErrorAtTargetMm =
        (transformPoint(sum.calibrationFit.trackerToFG, atTarget) - transformPoint(trackerToFG, atTarget)).norm();
  }

  // The tracked needle: tip along entry -> target between insertStart and insertEnd.
  const Mat4 fgToTracker = invertRigid(trackerToFG);
  const Mat3 R = needleOrientation(target - entry);
  const Mat4 referenceToFG = makeTranslation(Vec3(0, 70, 12)); // a sensor on the frame
  const Mat4 referenceToTracker = fgToTracker * referenceToFG;
  const int n = int(std::floor(o.duration * o.trackerRate + 1e-9));
  const int every = std::max(1, int(std::lround(o.trackerRate / o.monitorFps)));
  PlusSequence seq;
  seq.frameCount = n;
  seq.timestamps.resize(size_t(n));
  auto& needle = seq.transforms["NeedleToTracker"];
  auto& reference = seq.transforms["ReferenceToTracker"];
  needle.matrices.resize(size_t(n));
  needle.status.assign(size_t(n), "OK");
  reference.matrices.assign(size_t(n), referenceToTracker);
  reference.status.assign(size_t(n), "OK");
  const double t0 = 100; // recording clock, s
  for (int f = 0; f < n; ++f) {
    const double t = f / o.trackerRate;
    seq.timestamps[size_t(f)] = t0 + t;
    const double s = std::clamp((t - o.insertStart) / (insertEnd - o.insertStart), 0.0, 1.0);
    const Vec3 tip = entry + s * (target - entry);
    needle.matrices[size_t(f)] = fgToTracker * patientToFG * makeRigid(R, tip);
  }
  int images = 0;
  auto monitorAt = [&](int f) -> cv::Mat {
    if (f % every != 0) return {};
    const double t = f / o.trackerRate;
    const Shot* last = nullptr;
    for (const auto& s : shots)
      if (s.time <= t + 1e-9) last = &s;
    if (last) ++images;
    return last ? last->monitor : cv::Mat();
  };
  sum.recording = (out / "session.igs.mha").string();
  {
    ScopedTimer t("wrote " + sum.recording);
    writePlusSequenceWithImages(seq, o.size, o.size, CV_8UC1, Vec3(o.pixelSpacing, o.pixelSpacing, 1), monitorAt,
                                sum.recording, true);
  }
  sum.frames = n;
  sum.images = images;

  nlohmann::json shotsJson = nlohmann::json::array();
  for (const auto& s : shots)
    shotsJson.push_back(
        {{"time_s", s.time},
         {"timestamp", t0 + s.time},
         {"case", fs::path(s.dir).parent_path() == fs::absolute(out) || fs::path(s.dir).parent_path() == out
                      ? fs::path(s.dir).filename().string()
                      : s.dir},
         {"primary_deg", s.primary},
         {"FGToSource", jsonfields::toJson(s.FGToSource)},
         {"PatientToSource", jsonfields::toJson(s.patientToSource)}});
  const auto& fit = sum.calibrationFit;
  const nlohmann::json session{
      {"format", "mtfn-session/1"},
      {"recording", "session.igs.mha"},
      {"first_timestamp", t0},
      {"duration_s", o.duration},
      // mtfn serve --loop sends pass k with the timestamps shifted by k x this (frames / rate).
      {"loop_period_s", n / o.trackerRate},
      {"tracker_rate_hz", o.trackerRate},
      {"monitor_fps", o.monitorFps},
      {"image_device", "Image_Reference"},
      {"monitor",
       {{"image_size", {o.size, o.size}},
        {"pixel_spacing", {o.pixelSpacing, o.pixelSpacing}},
        {"i0", 255},
        {"gamma", kSessionMonitorGamma},
        {"polarity", "attenuating_dark"},
        {"line_integral", "-ln(v / i0) / gamma"},
        {"fluoro_region", {0, 0, o.size, o.size}}}},
      {"TrackerToFG", jsonfields::toJson(trackerToFG)},
      {"PatientToFG", jsonfields::toJson(patientToFG)},
      {"NeedleTipToNeedle", jsonfields::toJson(Mat4::Identity())},
      {"needle",
       {{"tool", "NeedleToTracker"},
        {"entry_ct_mm", {entry.x(), entry.y(), entry.z()}},
        {"target_ct_mm", {target.x(), target.y(), target.z()}},
        {"insert_start_s", o.insertStart},
        {"insert_end_s", insertEnd},
        {"tip",
         "entry + clamp((t - insert_start_s) / (insert_end_s - insert_start_s), 0, 1) (target - entry), t = timestamp - first_timestamp"}}},
      {"reference", {{"tool", "ReferenceToTracker"}, {"ReferenceToFG", jsonfields::toJson(referenceToFG)}}},
      {"calibration",
       {{"file", "TrackerToFG.json"},
        {"points", "pyramid_tips.csv"},
        {"digitiser_noise_mm", o.digitiserNoiseMm},
        {"spheres_from", o.pyramidCtPath.empty() ? "pyramid definition" : "pyramid CT"},
        {"FRE_mm", fit.fit.freMm},
        {"error_at_target_mm", sum.calibrationErrorAtTargetMm}}},
      {"navigation",
       {{"ct", fs::path(sum.ct).filename().string()},
        {"carm", "carm.json"},
        {"frame", "frame.json"},
        {"init", "init.json"}}},
      {"shots", shotsJson}};
  sum.truth = (out / "session.json").string();
  writeTextAtomically(sum.truth, session.dump(2) + "\n");

  char tx[3][32];
  for (int i = 0; i < 3; ++i) std::snprintf(tx[i], sizeof tx[i], "%.3f", target[i]);
  sum.navigateArguments = {"--ct",    sum.ct,   "--frame",         sum.frame,
                           "--carm",  sum.carm, "--calibration",   sum.calibration,
                           "--init",  sum.init, "--target",        tx[0],
                           tx[1],     tx[2],    "--monitor-gamma", std::to_string(kSessionMonitorGamma),
                           "--truth", sum.truth};
  return sum;
}

} // namespace mtfn::cli

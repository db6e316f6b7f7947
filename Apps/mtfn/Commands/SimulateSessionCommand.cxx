// mtfn simulate-session: a recorded navigation session as PlusServer would record it, for
// `mtfn serve` and the navigation: a needle moving from an entry point to a target in the
// CT, tracked at the tracker's rate, and the C-arm monitor showing the last X-ray shot
// (Docs/OpenIGTLink.md). Beside the Plus sequence: session.json (the truth) and one
// evaluation case folder per shot.
#include "CaseSimulation.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/PlusSequenceImages.h"
#include "IO/VolumeIO.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

namespace fs = std::filesystem;

struct SessionOptions {
  std::string ct, out, frameFile;
  double duration = 8, trackerRate = 40, monitorFps = 10, sid = 1000, sod = 600, pixelSpacing = 0.58, photons = 2000;
  double insertStart = 1, insertEnd = -1; // -1: duration - 1
  int size = 512;
  std::vector<double> shots{0.0, 4.0}, shotPrimary, entry, target;
  double primary = 0, secondary = 0;
  std::uint64_t seed = 1;
  bool json = false;
};

/// The tracker in the simulated room: T_MT^FG, the field generator's tracker frame seen from
/// the mounting frame (a fixed, plausible placement: the Aurora FG under the frame's centre,
/// turned 12 degrees about z).
constexpr double kMonitorGamma = 0.25;

Mat4 simulatedTrackerToFG() { return makeRigid(rotationFromEulerXYZ(Vec3(0, 0, 12 * M_PI / 180)), Vec3(15, -40, -65)); }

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

void run(const SessionOptions& o) {
  if (o.duration <= 0 || o.trackerRate <= 0 || o.monitorFps <= 0)
    throw InputError("duration and rates must be positive");
  if (o.monitorFps > o.trackerRate)
    throw InputError("--monitor-fps must not exceed --tracker-rate (one image per tracker frame at most)");
  if (o.shots.empty()) throw InputError("--shots: at least one X-ray shot");
  for (double t : o.shots)
    if (t < 0 || t >= o.duration)
      throw InputError("--shots: " + std::to_string(t) + " s is outside the session's 0 .. " +
                       std::to_string(o.duration) + " s");
  if (!o.shotPrimary.empty() && o.shotPrimary.size() != o.shots.size())
    throw InputError("--shot-primary needs one angle per shot");
  const double insertEnd = o.insertEnd < 0 ? o.duration - 1 : o.insertEnd;
  if (!(insertEnd > o.insertStart)) throw InputError("--insert-end must come after --insert-start");
  fs::create_directories(o.out);
  VolumeF ct;
  {
    ScopedTimer t("read CT " + o.ct);
    ct = readVolume(o.ct);
  }
  const Vec3 target = o.target.empty() ? ct.center() : Vec3(o.target[0], o.target[1], o.target[2]);
  const Vec3 entry = o.entry.empty() ? target + Vec3(30, -60, 20) : Vec3(o.entry[0], o.entry[1], o.entry[2]);
  if ((target - entry).norm() < 1) throw InputError("--entry and --target are the same point");
  const FrameDefinition frame =
      readFrame(o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile);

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
  for (size_t k = 0; k < o.shots.size(); ++k) {
    CaseRequest r;
    r.ctPath = o.ct;
    r.outDir = (fs::path(o.out) / ("shot_" + std::to_string(k))).string();
    r.frame = frame;
    r.scenario.primaryDeg = o.shotPrimary.empty() ? o.primary : o.shotPrimary[k];
    r.scenario.secondaryDeg = o.secondary;
    r.scenario.sod = o.sod;
    r.scenario.seed = o.seed + k;
    r.width = r.height = o.size;
    r.pixelSpacing = o.pixelSpacing;
    r.sid = o.sid;
    r.simulation.photons = o.photons;
    r.simulation.seed = o.seed + 100 * k;
    r.targets = {target};
    simulateCaseFolder(r, ct);
    const CaseTruth truth = readTruth(r.outDir + "/truth.json");
    const Mat4 p2fg = invertRigid(truth.FGToSource) * truth.PatientToSource;
    if (k == 0) patientToFG = p2fg;
    // What the monitor shows: the transmitted fraction through a display gamma, 255 for no
    // attenuation, v = 255 (counts / photons)^gamma, so line integral = -ln(v / 255) / gamma
    // (a linear display would leave a torso nearly black).
    const cv::Mat counts = readImage(r.outDir + "/fluoro.png");
    cv::Mat fraction, monitor;
    cv::pow(counts * (1.0 / o.photons), kMonitorGamma, fraction);
    fraction.convertTo(monitor, CV_8U, 255.0);
    shots.push_back({o.shots[k], r.outDir, monitor, truth.FGToSource, truth.PatientToSource, r.scenario.primaryDeg});
  }

  // The tracked needle: tip along entry -> target between insertStart and insertEnd.
  const Mat4 trackerToFG = simulatedTrackerToFG();
  const Mat4 fgToTracker = invertRigid(trackerToFG);
  const Mat3 R = needleOrientation(target - entry);
  const Mat4 referenceToTracker = fgToTracker * makeTranslation(Vec3(0, 70, 12)); // a sensor on the frame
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
  auto monitorAt = [&](int f) -> cv::Mat {
    if (f % every != 0) return {};
    const double t = f / o.trackerRate;
    const Shot* last = nullptr;
    for (const auto& s : shots)
      if (s.time <= t + 1e-9) last = &s;
    return last ? last->monitor : cv::Mat();
  };
  const std::string seqPath = (fs::path(o.out) / "session.igs.mha").string();
  {
    ScopedTimer t("wrote " + seqPath);
    writePlusSequenceWithImages(seq, o.size, o.size, CV_8UC1, Vec3(o.pixelSpacing, o.pixelSpacing, 1), monitorAt,
                                seqPath, true);
  }

  nlohmann::json shotsJson = nlohmann::json::array();
  for (const auto& s : shots)
    shotsJson.push_back({{"time_s", s.time},
                         {"timestamp", t0 + s.time},
                         {"case", fs::path(s.dir).filename().string()},
                         {"primary_deg", s.primary},
                         {"FGToSource", jsonfields::toJson(s.FGToSource)},
                         {"PatientToSource", jsonfields::toJson(s.patientToSource)}});
  const nlohmann::json session{
      {"format", "mtfn-session/1"},
      {"recording", "session.igs.mha"},
      {"first_timestamp", t0},
      {"duration_s", o.duration},
      {"tracker_rate_hz", o.trackerRate},
      {"monitor_fps", o.monitorFps},
      {"image_device", "Image_Reference"},
      {"monitor",
       {{"image_size", {o.size, o.size}},
        {"pixel_spacing", {o.pixelSpacing, o.pixelSpacing}},
        {"i0", 255},
        {"gamma", kMonitorGamma},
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
      {"reference",
       {{"tool", "ReferenceToTracker"}, {"ReferenceToFG", jsonfields::toJson(makeTranslation(Vec3(0, 70, 12)))}}},
      {"shots", shotsJson}};
  writeTextAtomically((fs::path(o.out) / "session.json").string(), session.dump(2) + "\n");
  if (o.json) {
    std::cout << nlohmann::json{{"out", o.out}, {"recording", seqPath}, {"frames", n}, {"shots", shots.size()}}.dump()
              << std::endl;
  } else {
    std::cout << "session " << seqPath << ": " << n << " tracker frames at " << o.trackerRate << " Hz over "
              << o.duration << " s, monitor at " << o.monitorFps << " fps showing " << shots.size()
              << " X-ray shot(s); truth in " << (fs::path(o.out) / "session.json").string() << "\n";
  }
}

void addSimulateSessionCommand(CLI::App& app) {
  auto o = std::make_shared<SessionOptions>();
  auto* cmd = app.add_subcommand(
      "simulate-session",
      "Simulate a recorded navigation session (Plus sequence for mtfn serve): a tracked needle moving from an entry point "
      "to a target in the CT, the C-arm monitor showing the last X-ray shot; session.json holds the truth and "
      "shot_<k>/ an evaluation case per shot.");
  cmd->add_option("--ct", o->ct, "Patient CT in HU")->required()->check(CLI::ExistingPath);
  cmd->add_option("--out", o->out, "Output folder (session.igs.mha, session.json, shot_<k>/)")->required();
  cmd->add_option("--frame", o->frameFile, "Mounting-frame definition (default: the bundled 19-fiducial frame)");
  cmd->add_option("--duration", o->duration, "Session length, s")->capture_default_str();
  cmd->add_option("--tracker-rate", o->trackerRate, "Tracker samples per second")->capture_default_str();
  cmd->add_option("--monitor-fps", o->monitorFps, "Monitor frames per second (<= tracker rate)")->capture_default_str();
  cmd->add_option("--shots", o->shots, "Times of the X-ray shots, s")->capture_default_str();
  cmd->add_option("--shot-primary", o->shotPrimary, "C-arm primary angle of each shot, deg (default: --primary)");
  cmd->add_option("--primary", o->primary, "C-arm primary angle, deg (LAO > 0)")->capture_default_str();
  cmd->add_option("--secondary", o->secondary, "C-arm secondary angle, deg (CRA > 0)")->capture_default_str();
  cmd->add_option("--entry", o->entry, "Needle entry point X Y Z (CT LPS mm; default: target + (30, -60, 20))")
      ->expected(3);
  cmd->add_option("--target", o->target, "Needle target X Y Z (CT LPS mm; default: the CT centre)")->expected(3);
  cmd->add_option("--insert-start", o->insertStart, "When the needle leaves the entry point, s")->capture_default_str();
  cmd->add_option("--insert-end", o->insertEnd, "When it reaches the target, s (default: duration - 1)");
  cmd->add_option("--size", o->size, "Monitor image width = height, px")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  cmd->add_option("--pixel-spacing", o->pixelSpacing, "mm per pixel at the detector")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sid", o->sid, "Source-image distance, mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--sod", o->sod, "Source-isocentre distance, mm")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--photons", o->photons, "Photons per pixel without attenuation")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
  cmd->add_flag("--json", o->json, "One JSON line on stdout");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"simulate-session", &addSimulateSessionCommand};
} // namespace
} // namespace mtfn::cli

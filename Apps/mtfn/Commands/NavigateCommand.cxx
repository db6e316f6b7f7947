// mtfn navigate: live navigation from an OpenIGTLink server (PlusServer or `mtfn serve`):
// the needle on the last X-ray shot (Eq. 1) and in the CT (Eq. 2) with slices through its
// tip, written as overlay and reslice PNGs, a pose log and a registration report
// (Docs/Navigation.md). --record keeps every received message as a Plus sequence file.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/MonitorLayoutIO.h"
#include "IO/PlusSequenceImages.h"
#include "IO/VolumeIO.h"
#include "Navigation/NavigationSession.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/NavigationFeed.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

namespace mtfn::cli {
namespace {

namespace fs = std::filesystem;
using namespace mtfn::igtlink;
using jsonfields::toJson;

struct NavigateOptions {
  std::string host = "127.0.0.1", ct, frame, calibration, carm, init, tipCalibration, layout, record, out, truth;
  int port = 18944;
  std::string tool = "NeedleToTracker", reference = "ReferenceToTracker", image = "Image_Reference";
  std::vector<double> target;
  double duration = 10, gamma = 1, i0 = 255, timeOffset = 0, overlayEvery = 1.0;
  bool json = false;
};

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(p * (v.size() - 1) + 0.5))];
}

/// Everything received, kept for --record (images shared, not copied).
struct Recorder {
  std::mutex mutex;
  std::vector<std::shared_ptr<const DeviceSample>> samples;
  void add(const std::shared_ptr<const DeviceSample>& s) {
    std::lock_guard<std::mutex> lock(mutex);
    samples.push_back(s);
  }
};

/// One frame per distinct sender timestamp (Plus sends a tracked frame's transforms and image
/// with one timestamp); a device without a message at a frame is written with status INVALID.
size_t writeRecording(Recorder& rec, const std::string& path) {
  std::lock_guard<std::mutex> lock(rec.mutex);
  std::vector<double> times;
  for (const auto& s : rec.samples)
    if (s->transform || s->image) times.push_back(s->senderTime);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  PlusSequence seq;
  seq.frameCount = int(times.size());
  seq.timestamps = times;
  std::vector<cv::Mat> images(times.size());
  int w = 0, h = 0, type = CV_8UC1;
  Vec3 spacing(1, 1, 1);
  auto frameOf = [&](double t) { return size_t(std::lower_bound(times.begin(), times.end(), t) - times.begin()); };
  size_t kept = 0;
  for (const auto& s : rec.samples) {
    const size_t f = frameOf(s->senderTime);
    if (s->transform) {
      auto& track = seq.transforms[s->deviceName];
      if (track.matrices.empty()) {
        track.matrices.assign(times.size(), Mat4::Identity());
        track.status.assign(times.size(), "INVALID");
      }
      track.matrices[f] = *s->transform;
      track.status[f] = s->toolStatus.empty() || s->toolStatus == "OK" ? "OK" : s->toolStatus;
      ++kept;
    } else if (s->image && !s->image->pixels.empty()) {
      const cv::Mat& p = s->image->pixels;
      if (w == 0) {
        w = p.cols, h = p.rows, type = p.type();
        spacing = s->image->spacing;
      }
      if (p.cols != w || p.rows != h || p.type() != type) {
        log("record: an image of another size or type left out of " + path);
        continue;
      }
      images[f] = p;
      ++kept;
    }
  }
  // A status INVALID matrix must still be rigid for the reader: carry the last valid one.
  for (auto& [name, track] : seq.transforms)
    for (size_t f = 1; f < times.size(); ++f)
      if (track.status[f] == "INVALID") track.matrices[f] = track.matrices[f - 1];
  if (w == 0) {
    writePlusSequence(seq, path);
  } else {
    writePlusSequenceWithImages(
        seq, w, h, type, spacing, [&](int f) { return images[size_t(f)]; }, path, true);
  }
  return kept;
}

struct Truth {
  Mat4 trackerToFG, patientToFG;
  Vec3 entry, target;
  double t0, start, end;
  struct Shot {
    double timestamp;
    Mat4 FGToSource, patientToSource;
  };
  std::vector<Shot> shots;
  Vec3 tipAt(double timestamp) const {
    const double s = std::clamp((timestamp - t0 - start) / (end - start), 0.0, 1.0);
    return entry + s * (target - entry);
  }
  const Shot& shotAt(double timestamp) const {
    const Shot* best = &shots.front();
    for (const auto& s : shots)
      if (std::abs(s.timestamp - timestamp) < std::abs(best->timestamp - timestamp)) best = &s;
    return *best;
  }
};

Truth readTruthFile(const std::string& path) {
  using namespace jsonfields;
  const json j = readJsonFile(path);
  if (text(field(j, "format", path), "format", path) != "mtfn-session/1") fail(path, "format is not mtfn-session/1");
  Truth t;
  t.trackerToFG = rigidField(j, "TrackerToFG", path);
  t.patientToFG = rigidField(j, "PatientToFG", path);
  const json& n = field(j, "needle", path);
  t.entry = vec<3>(field(n, "entry_ct_mm", path), "needle.entry_ct_mm", path);
  t.target = vec<3>(field(n, "target_ct_mm", path), "needle.target_ct_mm", path);
  t.start = number(field(n, "insert_start_s", path), "needle.insert_start_s", path);
  t.end = number(field(n, "insert_end_s", path), "needle.insert_end_s", path);
  t.t0 = number(field(j, "first_timestamp", path), "first_timestamp", path);
  for (const json& s : field(j, "shots", path))
    t.shots.push_back({number(field(s, "timestamp", path), "shots.timestamp", path), rigidField(s, "FGToSource", path),
                       rigidField(s, "PatientToSource", path)});
  if (t.shots.empty()) fail(path, "no shots");
  return t;
}

void run(const NavigateOptions& o) {
  if (!(o.duration > 0)) throw InputError("--duration must be positive");
  if (!o.target.empty() && o.target.size() != 3) throw InputError("--target needs X Y Z");
  fs::create_directories(fs::path(o.out) / "overlays");
  fs::create_directories(fs::path(o.out) / "reslices");

  NavigationConfig cfg;
  cfg.carm = readCArm(o.carm);
  cfg.frame = readFrame(o.frame);
  cfg.trackerToFG = readTrackerCalibration(o.calibration).trackerToFG;
  if (!o.init.empty()) cfg.initialPatientToFG = readInitPose(o.init);
  if (!o.tipCalibration.empty()) {
    const Mat4 tip = readToolCalibration(o.tipCalibration).tipToTool;
    cfg.tipInTool = tip.topRightCorner<3, 1>();
    cfg.shaftInTool = transformPoint(tip, Vec3(0, 0, 50));
  }
  if (!o.target.empty()) cfg.target = Vec3(o.target[0], o.target[1], o.target[2]);
  cfg.monitorGamma = o.gamma;
  cfg.monitorI0 = o.i0;
  cfg.trackerTimeOffset = o.timeOffset;
  if (!o.layout.empty()) cfg.layout = readMonitorLayout(o.layout);
  std::optional<Truth> truth;
  if (!o.truth.empty()) truth = readTruthFile(o.truth);
  std::shared_ptr<const VolumeF> ct;
  if (!o.ct.empty()) {
    ScopedTimer t("read CT " + o.ct);
    ct = std::make_shared<const VolumeF>(readVolume(o.ct));
  }

  NavigationSession session(cfg, ct);
  ClientOptions co;
  co.host = o.host;
  co.port = o.port;
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(co, store);
  Recorder recorder;
  if (!o.record.empty())
    client.setObserver([&recorder](const std::shared_ptr<const DeviceSample>& s) { recorder.add(s); });
  NavigationFeed feed(store, session, FeedNames{o.image, o.tool, o.reference});

  std::ofstream csv(fs::path(o.out) / "pose_log.csv");
  csv << "tool_timestamp,frame_timestamp,received_s,shot,eq1_u_px,eq1_v_px,tip_x_mm,tip_y_mm,tip_z_mm,target_mm,latency_ms,"
         "registration_running,flags";
  if (truth) csv << ",true_tip_x_mm,true_tip_y_mm,true_tip_z_mm,tip_error_3d_mm,true_u_px,true_v_px,tip_error_2d_px";
  csv << "\n";
  log("navigating from " + o.host + ":" + std::to_string(o.port) + " for " + fixed(o.duration, 1) + " s -> " + o.out);
  const auto start = NavClock::now();
  client.start();
  std::vector<double> latency, latencyBusy, err3d, err2dMm;
  std::optional<NavigationState> lastState;
  double nextOverlay = 0;
  int overlays = 0, toolUpdates = 0, frames = 0;
  const CArmCamera cam = cfg.carm.camera();
  while (NavClock::now() - start < std::chrono::duration<double>(o.duration)) {
    const bool busy = session.busy();
    const NavigationFeed::Poll p = feed.poll();
    frames += p.frame;
    if (p.tool) {
      const double ms = std::chrono::duration<double, std::milli>(NavClock::now() - p.toolSample->received).count();
      (busy ? latencyBusy : latency).push_back(ms);
      const NavigationState& st = *p.tool;
      ++toolUpdates;
      lastState = st;
      csv << fixed(st.toolSenderTime, 4) << "," << fixed(st.frameSenderTime, 4) << ","
          << fixed(std::chrono::duration<double>(p.toolSample->received - start).count(), 4) << "," << st.shot << ",";
      if (st.haveCalibration)
        csv << fixed(st.eq1.tip.x(), 3) << "," << fixed(st.eq1.tip.y(), 3) << "," << fixed(st.eq2.tip.x(), 3) << ","
            << fixed(st.eq2.tip.y(), 3) << "," << fixed(st.eq2.tip.z(), 3) << ","
            << (st.eq2.targetDistanceMm ? fixed(*st.eq2.targetDistanceMm, 3) : "") << ",";
      else csv << ",,,,,,";
      std::string flags;
      for (const auto& f : st.flags) flags += (flags.empty() ? "" : "|") + f;
      csv << fixed(ms, 4) << "," << busy << "," << flags;
      if (truth && st.haveCalibration) {
        const Vec3 tip = truth->tipAt(st.toolSenderTime);
        const Truth::Shot& shot = truth->shotAt(st.frameSenderTime);
        const Vec2 uv = cam.project(shot.FGToSource,
                                    transformPoint(truth->trackerToFG * p.toolSample->toolToTracker, cfg.tipInTool));
        const double e3 = (st.eq2.tip - tip).norm(), e2 = (st.eq1.tip - uv).norm();
        const bool settled = !st.hasFlag("registration_pending") && !st.hasFlag("no_shot");
        if (settled) {
          err3d.push_back(e3);
          err2dMm.push_back((st.eq1.tip - uv).cwiseProduct(cfg.carm.pixelSpacing).norm());
        }
        csv << "," << fixed(tip.x(), 3) << "," << fixed(tip.y(), 3) << "," << fixed(tip.z(), 3) << "," << fixed(e3, 4)
            << "," << fixed(uv.x(), 3) << "," << fixed(uv.y(), 3) << "," << fixed(e2, 4);
      } else if (truth) {
        csv << ",,,,,,,";
      }
      csv << "\n";
      const double now = std::chrono::duration<double>(NavClock::now() - start).count();
      if (st.haveCalibration && now >= nextOverlay) {
        const cv::Mat img = session.shotImage();
        if (!img.empty()) {
          char name[64];
          std::snprintf(name, sizeof name, "overlay_%04d.png", overlays++);
          writeColorImage(drawRoadmap(img, st.eq1), (fs::path(o.out) / "overlays" / name).string());
        }
        nextOverlay = now + o.overlayEvery;
      }
    }
    if (!p.frame && !p.tool) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  client.stop();
  session.waitIdle(30);
  csv.close();
  const ClientStats stats = client.stats();

  // The slices through the last tip.
  const NavigationState fin = session.state();
  std::vector<std::string> reslices;
  if (ct && lastState && lastState->haveCalibration) {
    const NavigationState& st = *lastState;
    const Vec3 shaft = transformPoint(st.eq2.toolToPatient, cfg.shaftInTool);
    for (const auto& plane : st.planes) {
      const cv::Mat s = reslice(*ct, plane, 256, 256, 0.75);
      const std::string path = (fs::path(o.out) / "reslices" / (plane.name + ".png")).string();
      writeColorImage(drawReslice(s, plane, 0.75, st.eq2.tip, shaft, cfg.target), path);
      reslices.push_back(path);
    }
  }

  // The registration report.
  nlohmann::json shots = nlohmann::json::array();
  std::vector<double> warmSeconds;
  for (const ShotReport& r : session.shotReports()) {
    nlohmann::json j{{"index", r.index},
                     {"timestamp", r.senderTime},
                     {"pose_ok", r.poseOk},
                     {"fiducials", r.fiducials},
                     {"pnp_rms_px", r.pnpRmsPx},
                     {"registered", r.registered},
                     {"warm_start", r.warmStart},
                     {"cancelled", r.cancelled},
                     {"cost", r.cost},
                     {"evaluations", r.evaluations},
                     {"pose_seconds", r.poseSeconds},
                     {"registration_seconds", r.seconds},
                     {"shot_to_ready_seconds", r.shotToReadySeconds},
                     {"flags", r.flags},
                     {"notes", r.notes},
                     {"FGToSource", toJson(r.FGToSource)},
                     {"PatientToSource", toJson(r.patientToSource)}};
    if (r.sidReadMm) j["sid_read_mm"] = *r.sidReadMm;
    if (truth && r.poseOk) {
      const Truth::Shot& ts = truth->shotAt(r.senderTime);
      const Mat4 d = r.patientToSource * invertRigid(ts.patientToSource);
      const Vec3 at = truth->target;
      j["truth"] = {{"registration_rotation_deg", rotationAngle(d.topLeftCorner<3, 3>()) * 180 / M_PI},
                    {"registration_error_at_target_mm",
                     (transformPoint(r.patientToSource, at) - transformPoint(ts.patientToSource, at)).norm()},
                    {"pose_rotation_deg",
                     rotationAngle((r.FGToSource * invertRigid(ts.FGToSource)).topLeftCorner<3, 3>()) * 180 / M_PI}};
    }
    if (r.warmStart && r.registered) warmSeconds.push_back(r.shotToReadySeconds);
    shots.push_back(j);
  }
  nlohmann::json summary{
      {"format", "mtfn-navigation/1"},
      {"duration_s", o.duration},
      {"frames_polled", frames},
      {"tool_updates", toolUpdates},
      {"latency_ms", {{"p50", percentile(latency, 0.5)}, {"p99", percentile(latency, 0.99)}, {"n", latency.size()}}},
      {"latency_during_registration_ms",
       {{"p50", percentile(latencyBusy, 0.5)}, {"p99", percentile(latencyBusy, 0.99)}, {"n", latencyBusy.size()}}},
      {"client", {{"connects", stats.connects}, {"bad_crc", stats.badCrc}, {"malformed", stats.malformed}}},
      {"final_flags", fin.flags},
      {"shots", shots},
      {"overlays", overlays},
      {"reslices", reslices}};
  if (truth) {
    summary["tip_error_3d_mm"] = {{"p50", percentile(err3d, 0.5)},
                                  {"max", err3d.empty() ? std::nan("") : *std::max_element(err3d.begin(), err3d.end())},
                                  {"n", err3d.size()}};
    summary["tip_error_2d_mm"] = {
        {"p50", percentile(err2dMm, 0.5)},
        {"max", err2dMm.empty() ? std::nan("") : *std::max_element(err2dMm.begin(), err2dMm.end())}};
  }
  if (!o.record.empty()) {
    ScopedTimer t("record " + o.record);
    summary["recorded_messages"] = writeRecording(recorder, o.record);
  }
  writeTextAtomically((fs::path(o.out) / "registration_report.json").string(), summary.dump(2) + "\n");

  if (o.json) {
    std::cout << summary.dump() << std::endl;
  } else {
    std::cout << "navigated " << toolUpdates << " tool updates, " << session.shotReports().size() << " shot(s)\n";
    for (const ShotReport& r : session.shotReports()) {
      std::cout << "  shot " << r.index << ": " << r.fiducials << " fiducials, PnP " << fixed(r.pnpRmsPx, 2) << " px";
      if (r.registered)
        std::cout << ", registration " << (r.warmStart ? "warm" : "cold") << " cost " << fixed(r.cost, 3) << " in "
                  << fixed(r.seconds, 2) << " s (shot -> ready " << fixed(r.shotToReadySeconds, 2) << " s)";
      if (r.cancelled) std::cout << ", cancelled by a newer shot";
      for (const auto& f : r.flags) std::cout << " [" << f << "]";
      std::cout << "\n";
    }
    std::cout << "  latency read -> Eq. 1/Eq. 2 updated: p50 " << fixed(percentile(latency, 0.5), 3) << " ms, p99 "
              << fixed(percentile(latency, 0.99), 3) << " ms (" << latency.size() << "); during a registration p50 "
              << fixed(percentile(latencyBusy, 0.5), 3) << " ms, p99 " << fixed(percentile(latencyBusy, 0.99), 3)
              << " ms (" << latencyBusy.size() << ")\n";
    if (truth)
      std::cout << "  tip error against the truth: 3D p50 " << fixed(percentile(err3d, 0.5), 3) << " mm, max "
                << fixed(err3d.empty() ? NAN : *std::max_element(err3d.begin(), err3d.end()), 3) << " mm; 2D p50 "
                << fixed(percentile(err2dMm, 0.5), 3) << " mm at the detector\n";
    std::cout << "  wrote " << o.out << "/pose_log.csv, registration_report.json, overlays/ (" << overlays
              << "), reslices/ (" << reslices.size() << ")" << (o.record.empty() ? "" : ", " + o.record) << "\n";
  }
  if (toolUpdates == 0)
    throw ProcessingError("no " + o.tool + " transform arrived from " + o.host + ":" + std::to_string(o.port));
  if (!fin.flags.empty() && fin.flags != std::vector<std::string>{"stale_tool"}) setExitCode(Flagged);
}

void addNavigateCommand(CLI::App& app) {
  auto o = std::make_shared<NavigateOptions>();
  auto* cmd = app.add_subcommand(
      "navigate",
      "Live navigation from an OpenIGTLink server: the needle on the last X-ray shot (Eq. 1) and in the "
      "CT (Eq. 2), overlay and reslice PNGs, a pose log and a registration report (Docs/Navigation.md)");
  cmd->add_option("--host", o->host, "Server address")->capture_default_str();
  cmd->add_option("--port", o->port, "Server port")->capture_default_str();
  cmd->add_option("--ct", o->ct, "Patient CT (HU); without it Eq. 2 uses --init as the patient pose")
      ->check(CLI::ExistingFile);
  cmd->add_option("--frame", o->frame, "Mounting-frame definition (frame.json)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calibration", o->calibration, "Tracker calibration TrackerToFG.json")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--carm", o->carm, "C-arm geometry of the fluoro image (carm.json: image size, pixel spacing, SID)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--init", o->init, "The registration's first start T_Patient^FG (init.json)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tip-calibration", o->tipCalibration,
                  "Needle tip calibration (default: the tip at the sensor origin, shaft along +z)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--layout", o->layout, "Monitor layout: crop the fluoro region, read the SID")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tool", o->tool, "Navigated tool's transform")->capture_default_str();
  cmd->add_option("--reference", o->reference, "Reference sensor on the frame")->capture_default_str();
  cmd->add_option("--image", o->image, "Image device")->capture_default_str();
  cmd->add_option("--target", o->target, "Planned target X Y Z (CT LPS mm)")->expected(3);
  cmd->add_option("--monitor-gamma", o->gamma, "Monitor display gamma: line integral = -ln(v / i0) / gamma")
      ->capture_default_str();
  cmd->add_option("--monitor-i0", o->i0, "Monitor grey of no attenuation")->capture_default_str();
  cmd->add_option("--time-offset", o->timeOffset, "s added to tracker timestamps to match the image's")
      ->capture_default_str();
  cmd->add_option("--record", o->record, "Save everything received as a Plus sequence (.igs.mha)");
  cmd->add_option("--truth", o->truth, "session.json of a simulated session: errors against its truth in the log");
  cmd->add_option("--duration", o->duration, "Seconds to navigate")->capture_default_str();
  cmd->add_option("--overlay-every", o->overlayEvery, "Seconds between overlay PNGs")->capture_default_str();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_flag("--json", o->json, "The report as one JSON line on stdout");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"navigate", &addNavigateCommand};
} // namespace
} // namespace mtfn::cli

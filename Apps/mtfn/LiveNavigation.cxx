#include "LiveNavigation.h"

#include "CommandSupport.h"
#include "TipPathPlot.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/PlusSequenceRecorder.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/NavigationFeed.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace mtfn::cli {

namespace fs = std::filesystem;
using namespace mtfn::igtlink;

double SessionTruth::sessionTime(double timestamp) const {
  const double t = timestamp - t0;
  if (!(loopPeriod > 0) || t < loopPeriod - 1e-6) return t;
  return t - std::floor((t + 1e-6) / loopPeriod) * loopPeriod;
}

Vec3 SessionTruth::tipAt(double timestamp) const {
  const double s = std::clamp((sessionTime(timestamp) - start) / (end - start), 0.0, 1.0);
  return entry + s * (target - entry);
}

const SessionTruth::Shot& SessionTruth::shotAt(double timestamp) const {
  const double t = sessionTime(timestamp);
  const Shot* last = &shots.front();
  for (const auto& s : shots)
    if (s.timestamp - t0 <= t + 1e-6) last = &s;
  return *last;
}

SessionTruth readSessionTruth(const std::string& path) {
  using namespace jsonfields;
  const json j = readJsonFile(path);
  if (text(field(j, "format", path), "format", path) != "mtfn-session/1") fail(path, "format is not mtfn-session/1");
  SessionTruth t;
  t.trackerToFG = rigidField(j, "TrackerToFG", path);
  t.patientToFG = rigidField(j, "PatientToFG", path);
  const json& n = field(j, "needle", path);
  t.entry = vec<3>(field(n, "entry_ct_mm", path), "needle.entry_ct_mm", path);
  t.target = vec<3>(field(n, "target_ct_mm", path), "needle.target_ct_mm", path);
  t.start = number(field(n, "insert_start_s", path), "needle.insert_start_s", path);
  t.end = number(field(n, "insert_end_s", path), "needle.insert_end_s", path);
  if (!(t.end > t.start)) fail(path, "needle.insert_end_s must come after needle.insert_start_s");
  t.t0 = number(field(j, "first_timestamp", path), "first_timestamp", path);
  if (j.contains("loop_period_s")) t.loopPeriod = number(j["loop_period_s"], "loop_period_s", path);
  for (const json& s : field(j, "shots", path))
    t.shots.push_back({number(field(s, "timestamp", path), "shots.timestamp", path), rigidField(s, "FGToSource", path),
                       rigidField(s, "PatientToSource", path)});
  if (t.shots.empty()) fail(path, "no shots");
  std::sort(t.shots.begin(), t.shots.end(), [](const auto& a, const auto& b) { return a.timestamp < b.timestamp; });
  return t;
}

namespace {

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

nlohmann::json tailJson(const Tail& t) {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  return {{"p50", num(t.p50)}, {"p99", num(t.p99)}, {"max", num(t.max)}, {"mean", num(t.mean)}, {"n", t.n}};
}

/// --record: every transform and image received, written to disk as it arrives
/// (IO/PlusSequenceRecorder) on a thread of its own, since compressing a 1 MB frame costs
/// milliseconds the receive thread must not wait for. The queue holds at most kMaxQueuedBytes
/// (a disk that cannot keep up); beyond that messages are dropped and counted, loudly.
class Recorder {
public:
  static constexpr size_t kMaxQueuedBytes = size_t(512) << 20;
  explicit Recorder(const std::string& path) : rec_(path), thread_([this] { run(); }) {}
  ~Recorder() { stopThread(); }
  void add(const std::shared_ptr<const DeviceSample>& s) {
    if (!s->transform && !(s->image && !s->image->pixels.empty())) return;
    const size_t bytes = s->image ? s->image->pixels.total() * s->image->pixels.elemSize() : 128;
    std::lock_guard<std::mutex> lock(mutex_);
    if (queuedBytes_ + bytes > kMaxQueuedBytes) {
      ++dropped_;
      return;
    }
    queue_.push_back(s);
    queuedBytes_ += bytes;
    cv_.notify_one();
  }
  /// After the client stopped: the queue drained, the file written. Returns what was kept.
  PlusRecordingStats finish() {
    stopThread();
    if (error_) std::rethrow_exception(error_);
    PlusRecordingStats st = rec_.finish();
    if (dropped_ > 0)
      log("record: " + std::to_string(dropped_) + " messages NOT recorded: the disk could not keep up with " +
          rec_.path());
    return st;
  }
  uint64_t dropped() const { return dropped_; }

private:
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      const std::shared_ptr<const DeviceSample> s = queue_.front();
      queue_.pop_front();
      queuedBytes_ -= s->image ? s->image->pixels.total() * s->image->pixels.elemSize() : 128;
      lock.unlock();
      try {
        if (!error_) {
          if (s->transform) rec_.addTransform(s->senderTime, s->deviceName, *s->transform, s->toolStatus);
          else rec_.addImage(s->senderTime, s->image->pixels, s->image->spacing);
        }
      } catch (...) {
        error_ = std::current_exception(); // kept, rethrown by finish(); the partial files stay
      }
      lock.lock();
    }
  }
  void stopThread() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

  PlusSequenceRecorder rec_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<const DeviceSample>> queue_;
  size_t queuedBytes_ = 0;
  uint64_t dropped_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_; // last: started once everything above exists
};

/// Overlay PNGs drawn and written on a thread of their own: a PNG costs tens of ms, which
/// the navigation loop must not wait for. At most a few wait; more are left out (counted).
class OverlayWriter {
public:
  explicit OverlayWriter(std::string dir) : dir_(std::move(dir)), thread_([this] { run(); }) {}
  ~OverlayWriter() { finish(); }
  void add(const cv::Mat& image, const ProjectedTool& tool) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= 4) {
      ++skipped_;
      return;
    }
    queue_.push_back({image, tool, next_++});
    cv_.notify_one();
  }
  int finish() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    if (thread_.joinable()) thread_.join();
    return written_;
  }

private:
  struct Item {
    cv::Mat image;
    ProjectedTool tool;
    int index;
  };
  void run() {
    for (;;) {
      Item item;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;
        item = queue_.front();
        queue_.pop_front();
      }
      char name[64];
      std::snprintf(name, sizeof name, "overlay_%04d.png", item.index);
      try {
        writeColorImage(drawRoadmap(item.image, item.tool), (fs::path(dir_) / name).string());
        ++written_;
      } catch (const std::exception& e) { log(std::string("overlay: ") + e.what()); }
    }
  }
  std::string dir_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  bool stop_ = false;
  int next_ = 0, written_ = 0, skipped_ = 0;
  std::thread thread_;
};

} // namespace

LiveNavigationSummary navigateLive(const LiveNavigationRequest& o) {
  if (!(o.duration > 0)) throw InputError("--duration must be positive");
  keepFreedBuffersForReuse(); // frame after frame for as long as the session runs
  const fs::path out(o.out);
  fs::create_directories(out / "overlays");
  fs::create_directories(out / "reslices");
  const NavigationConfig& cfg = o.config;
  NavigationSession session(cfg, o.ct);
  ClientOptions co;
  co.host = o.host;
  co.port = o.port;
  auto store = std::make_shared<DeviceStore>();
  // Before the client: destroyed after it, so the client's thread never calls a dead recorder.
  std::unique_ptr<Recorder> recorder;
  if (!o.record.empty()) recorder = std::make_unique<Recorder>(o.record);
  IgtlClient client(co, store);
  if (recorder) client.setObserver([r = recorder.get()](const std::shared_ptr<const DeviceSample>& s) { r->add(s); });
  NavigationFeed feed(store, session, FeedNames{o.image, o.tool, o.reference});
  const std::optional<SessionTruth>& truth = o.truth;

  LiveNavigationSummary sum;
  sum.poseLog = (out / "pose_log.csv").string();
  std::ofstream csv(sum.poseLog);
  if (!csv) throw InputError("cannot write " + sum.poseLog);
  csv << "tool_timestamp,frame_timestamp,received_s,shot,eq1_u_px,eq1_v_px,tip_x_mm,tip_y_mm,tip_z_mm,target_mm,latency_ms,"
         "registration_running,flags";
  if (truth) csv << ",true_tip_x_mm,true_tip_y_mm,true_tip_z_mm,tip_error_3d_mm,true_u_px,true_v_px,tip_error_2d_px";
  csv << "\n";
  log("navigating from " + o.host + ":" + std::to_string(o.port) + " for at most " + fixed(o.duration, 1) + " s -> " +
      o.out);
  OverlayWriter overlays((out / "overlays").string());
  const auto start = NavClock::now();
  client.start();
  // Bounded, whatever the session's length (Docs/BadInput.md "Soak"): the pose log on disk holds every row.
  TailAccumulator latency, latencyBusy, err3d, err2dPx, err2dMm;
  // Eq. 1's error split (with a truth): the pose's share (the P in use on the true tip) and
  // the calibration's (the true camera on the tip as the calibrated chain places it).
  TailAccumulator poseShare, calibrationShare;
  TipPathDecimator path;
  auto detectorMm = [&](const Mat34& P, const Vec3& x, const Vec2& truePx) {
    const Vec3 h = P * x.homogeneous();
    return (h.head<2>() / h.z() - truePx).cwiseProduct(cfg.carm.pixelSpacing).norm();
  };
  // true FG -> what the chain sees
  const Mat4 calibrated = truth ? Mat4(cfg.trackerToFG * invertRigid(truth->trackerToFG)) : Mat4::Identity();
  std::optional<NavigationState> lastState;
  double nextOverlay = 0;
  const CArmCamera cam = cfg.carm.camera();
  auto lastArrival = NavClock::now();
  bool anything = false;
  uint64_t generation = store->generation();
  while (NavClock::now() - start < std::chrono::duration<double>(o.duration) && !(o.stop && *o.stop)) {
    const bool busy = session.busy();
    const NavigationFeed::Poll p = feed.poll();
    sum.framesPolled += p.frame;
    const auto now = NavClock::now();
    if (store->generation() != generation) {
      generation = store->generation();
      lastArrival = now;
      anything = true;
    } else if (o.idleStop > 0 && anything && std::chrono::duration<double>(now - lastArrival).count() > o.idleStop) {
      break;
    }
    if (p.tool) {
      const double ms = std::chrono::duration<double, std::milli>(now - p.toolSample->received).count();
      (busy ? latencyBusy : latency).add(ms);
      const NavigationState& st = *p.tool;
      ++sum.toolUpdates;
      lastState = st;
      const double t = std::chrono::duration<double>(p.toolSample->received - start).count();
      csv << fixed(st.toolSenderTime, 4) << "," << fixed(st.frameSenderTime, 4) << "," << fixed(t, 4) << "," << st.shot
          << ",";
      if (st.haveCalibration)
        csv << fixed(st.eq1.tip.x(), 3) << "," << fixed(st.eq1.tip.y(), 3) << "," << fixed(st.eq2.tip.x(), 3) << ","
            << fixed(st.eq2.tip.y(), 3) << "," << fixed(st.eq2.tip.z(), 3) << ","
            << (st.eq2.targetDistanceMm ? fixed(*st.eq2.targetDistanceMm, 3) : "") << ",";
      else csv << ",,,,,,";
      std::string flags;
      for (const auto& f : st.flags) flags += (flags.empty() ? "" : "|") + f;
      csv << fixed(ms, 4) << "," << busy << "," << flags;
      TipPathSample ps;
      ps.t = t;
      ps.tip = st.eq2.tip;
      if (truth && st.haveCalibration) {
        const Vec3 tip = truth->tipAt(st.toolSenderTime);
        const SessionTruth::Shot& shot = truth->shotAt(st.frameSenderTime);
        // The true tip in FG through the true camera of the shot on the monitor.
        const Vec2 uv = cam.project(shot.FGToSource, transformPoint(truth->patientToFG, tip));
        const double e3 = (st.eq2.tip - tip).norm(), e2 = (st.eq1.tip - uv).norm();
        const double e2mm = (st.eq1.tip - uv).cwiseProduct(cfg.carm.pixelSpacing).norm();
        ps.truth = tip;
        // 2D: the shot's P is in use as soon as its pose is; 3D also needs its registration.
        err2dPx.add(e2);
        err2dMm.add(e2mm);
        const Vec3 tipFG = transformPoint(truth->patientToFG, tip);
        poseShare.add(detectorMm(st.P, tipFG, uv));
        calibrationShare.add(detectorMm(cam.projectionMatrix(shot.FGToSource), transformPoint(calibrated, tipFG), uv));
        ps.error2dMm = e2mm;
        if (!st.hasFlag("registration_pending")) {
          err3d.add(e3);
          ps.error3dMm = e3;
        }
        csv << "," << fixed(tip.x(), 3) << "," << fixed(tip.y(), 3) << "," << fixed(tip.z(), 3) << "," << fixed(e3, 4)
            << "," << fixed(uv.x(), 3) << "," << fixed(uv.y(), 3) << "," << fixed(e2, 4);
      } else if (truth) {
        csv << ",,,,,,,";
      }
      csv << "\n";
      if (st.haveCalibration) path.add(ps);
      if (st.haveCalibration && !st.hasFlag("registration_pending")) ++sum.settledUpdates;
      if (o.stopAfterSettled > 0 && sum.settledUpdates >= o.stopAfterSettled) break;
      if (st.haveCalibration && t >= nextOverlay) {
        const cv::Mat img = session.shotImage();
        if (!img.empty()) overlays.add(img, st.eq1);
        nextOverlay = t + o.overlayEvery;
      }
    }
    if (!p.frame && !p.tool) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  client.stop();
  sum.overlays = overlays.finish();
  if (!session.waitIdle(60)) log("the registration worker was still busy 60 s after the stream ended");
  csv.close();
  const ClientStats stats = client.stats();
  sum.connects = stats.connects;
  sum.badCrc = stats.badCrc;
  sum.malformed = stats.malformed;
  sum.messages = stats.messages;
  sum.latencyMs = latency.tail();
  sum.latencyBusyMs = latencyBusy.tail();
  sum.tipError3dMm = err3d.tail();
  sum.tipError2dPx = err2dPx.tail();
  sum.tipError2dMm = err2dMm.tail();
  sum.shots = session.shotReports();
  if (truth) {
    // Eq. 1's error split, and the pose's share on the roadmap experiment's needles.
    std::map<int, const ShotReport*> byIndex;
    for (const ShotReport& r : sum.shots)
      if (r.poseOk && !r.cancelled) byIndex[r.index] = &r;
    std::vector<double> grid;
    for (const auto& [index, r] : byIndex) {
      const Mat4 trueFGToSource = truth->shotAt(r->senderTime).FGToSource;
      double total = 0;
      int n = 0;
      for (double x : {-40.0, 0.0, 40.0})
        for (double y : {-40.0, 0.0, 40.0})
          for (double z : {40.0, 90.0, 140.0}) {
            const Vec3 p(x, y, z);
            total += detectorMm(r->P, p, cam.project(trueFGToSource, p));
            ++n;
          }
      grid.push_back(total / n);
    }
    sum.tipError2dPoseMm = poseShare.tail();
    sum.tipError2dCalibrationMm = calibrationShare.tail();
    sum.roadmapGridPoseMm = tailOf(grid);
  }
  sum.finalFlags = session.state().flags;

  // The slices through the last tip.
  if (o.ct && lastState && lastState->haveCalibration) {
    const NavigationState& st = *lastState;
    const Vec3 shaft = transformPoint(st.eq2.toolToPatient, cfg.shaftInTool);
    for (const auto& plane : st.planes) {
      const cv::Mat s = reslice(*o.ct, plane, 256, 256, 0.75);
      const std::string p = (out / "reslices" / (plane.name + ".png")).string();
      writeColorImage(drawReslice(s, plane, 0.75, st.eq2.tip, shaft, cfg.target), p);
      sum.reslices.push_back(p);
    }
  }
  sum.plot = (out / "tip_path.png").string();
  writeColorImage(drawTipPath(path.samples()), sum.plot);

  // The registration report.
  nlohmann::json shots = nlohmann::json::array();
  for (const ShotReport& r : sum.shots) {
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
                     {"worker_cpu_seconds", r.cpuSeconds},
                     {"process_cpu_seconds", r.processCpuSeconds},
                     {"flags", r.flags},
                     {"notes", r.notes},
                     {"P", jsonfields::toJson(r.P)},
                     {"FGToSource", jsonfields::toJson(r.FGToSource)},
                     {"PatientToSource", jsonfields::toJson(r.patientToSource)},
                     {"PatientToFGInUse", jsonfields::toJson(r.patientToFGInUse)},
                     {"fused_registrations", r.fusedCount}};
    if (r.sidReadMm) j["sid_read_mm"] = *r.sidReadMm;
    if (truth && r.poseOk && !r.cancelled) {
      const SessionTruth::Shot& ts = truth->shotAt(r.senderTime);
      const Vec3 at = truth->target;
      // What Eq. 2 inherits: the patient pose in the frame, (T_FG^Source)^-1 T_Patient^Source.
      const Mat4 p2fg = invertRigid(r.FGToSource) * r.patientToSource;
      j["truth"] = {{"patient_to_fg_rotation_deg",
                     rotationAngle((p2fg * invertRigid(truth->patientToFG)).topLeftCorner<3, 3>()) * 180 / M_PI},
                    {"patient_to_fg_error_at_target_mm",
                     (transformPoint(p2fg, at) - transformPoint(truth->patientToFG, at)).norm()},
                    {"in_use_error_at_target_mm",
                     (transformPoint(r.patientToFGInUse, at) - transformPoint(truth->patientToFG, at)).norm()},
                    {"start_error_at_target_mm",
                     (transformPoint(cfg.initialPatientToFG, at) - transformPoint(truth->patientToFG, at)).norm()},
                    {"pose_rotation_deg",
                     rotationAngle((r.FGToSource * invertRigid(ts.FGToSource)).topLeftCorner<3, 3>()) * 180 / M_PI},
                    {"target_projection_error_px",
                     (cam.project(r.patientToSource, at) - cam.project(ts.patientToSource, at)).norm()}};
    }
    shots.push_back(j);
  }
  nlohmann::json summary{{"format", "mtfn-navigation/1"},
                         {"duration_s", o.duration},
                         {"frames_polled", sum.framesPolled},
                         {"tool_updates", sum.toolUpdates},
                         {"settled_updates", sum.settledUpdates},
                         {"latency_ms", tailJson(sum.latencyMs)},
                         {"latency_during_registration_ms", tailJson(sum.latencyBusyMs)},
                         {"client",
                          {{"connects", stats.connects},
                           {"messages", stats.messages},
                           {"bad_crc", stats.badCrc},
                           {"malformed", stats.malformed}}},
                         {"final_flags", sum.finalFlags},
                         {"shots", shots},
                         {"overlays", sum.overlays},
                         {"reslices", sum.reslices},
                         {"plot", sum.plot}};
  if (truth) {
    summary["tip_error_3d_mm"] = tailJson(sum.tipError3dMm);
    summary["tip_error_2d_px"] = tailJson(sum.tipError2dPx);
    summary["tip_error_2d_mm"] = tailJson(sum.tipError2dMm);
    summary["tip_error_2d_pose_share_mm"] = tailJson(sum.tipError2dPoseMm);
    summary["tip_error_2d_calibration_share_mm"] = tailJson(sum.tipError2dCalibrationMm);
    summary["roadmap_needles_pose_share_mm"] = tailJson(sum.roadmapGridPoseMm);
  }
  if (!o.record.empty()) {
    ScopedTimer t("record " + o.record);
    const PlusRecordingStats r = recorder->finish();
    sum.recordedMessages = r.transforms + r.images;
    summary["recorded_messages"] = sum.recordedMessages;
    summary["recording"] = {{"frames", r.frames},
                            {"transforms", r.transforms},
                            {"images", r.images},
                            {"late", r.late},
                            {"left_out", r.leftOut},
                            {"duplicates", r.duplicates},
                            {"dropped", recorder->dropped()}};
  }
  sum.report = (out / "registration_report.json").string();
  writeTextAtomically(sum.report, summary.dump(2) + "\n");
  return sum;
}

} // namespace mtfn::cli

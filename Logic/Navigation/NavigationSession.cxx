#include "Navigation/NavigationSession.h"

#include "Conditioning/MonitorConditioning.h"
#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Monitor/OverlayReader.h"
#include "Navigation/TaskPairRunner.h"
#include "Pose/CArmPoseEstimator.h"
#include "Registration/CaseRegistration.h"
#include "Registration/FrameMask.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>

namespace mtfn {

namespace {

double seconds(NavClock::duration d) { return std::chrono::duration<double>(d).count(); }

/// CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID) or of the process, s.
double cpuSeconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Rotation (deg) and translation (mm) between two rigid transforms.
std::pair<double, double> rigidDifference(const Mat4& a, const Mat4& b) {
  const Mat4 d = invertRigid(a) * b;
  return {rotationAngle(d.topLeftCorner<3, 3>()) * 180 / M_PI,
          (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm()};
}

cv::Mat grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

/// The mean of rigid transforms: translations averaged, the rotation the chordal mean (the
/// rotation nearest the averaged matrices), which for the ~0.1 degree spread of
/// registrations is the mean rotation to far below what matters.
Mat4 meanRigid(const std::vector<Mat4>& transforms) {
  Mat3 r = Mat3::Zero();
  Vec3 t = Vec3::Zero();
  for (const Mat4& m : transforms) {
    r += m.topLeftCorner<3, 3>();
    t += m.topRightCorner<3, 1>();
  }
  return makeRigid(nearestRotation(r / double(transforms.size())), t / double(transforms.size()));
}

void addFlag(std::vector<std::string>& flags, const std::string& f) {
  if (std::find(flags.begin(), flags.end(), f) == flags.end()) flags.push_back(f);
}

} // namespace

int resolvedWarmThreads(int requested) { return requested > 0 ? requested : defaultThreadCount() >= 3 ? 2 : 1; }

bool registrationCostSuspect(double cost, const std::vector<double>& good, const NavigationConfig& c,
                             std::string* why) {
  if (!(cost <= c.suspectAbsoluteCost)) {
    if (why)
      *why = "cost " + std::to_string(cost) + " above the absolute threshold " + std::to_string(c.suspectAbsoluteCost);
    return true;
  }
  if (good.size() < 2) return false;
  const double m = median(good);
  std::vector<double> dev;
  for (double g : good) dev.push_back(std::abs(g - m));
  const double margin = std::max(c.suspectMinMargin, c.suspectMads * median(dev));
  if (cost <= m + margin) return false;
  if (why)
    *why = "cost " + std::to_string(cost) + " above this patient's good registrations (median " + std::to_string(m) +
           " + " + std::to_string(margin) + ")";
  return true;
}

bool NavigationState::hasFlag(const std::string& f) const {
  return std::find(flags.begin(), flags.end(), f) != flags.end();
}

/// The geometry in use: the last shot's P and C-arm pose, the patient pose (registered, or
/// the last good one carried over), and the flags that shot left.
struct NavigationSession::Calibration {
  int shot = -1;
  double frameSenderTime = 0;
  Mat34 P = Mat34::Zero();
  Mat4 FGToSource = Mat4::Identity(), patientToSource = Mat4::Identity();
  cv::Mat image;
  std::vector<std::string> flags;
};

struct NavigationSession::Job {
  MonitorFrame frame;
  int index = 0;
  std::optional<Mat4> reference;
  CancellationToken cancel;
};

struct NavigationSession::Prepared {
  std::optional<LevelVolumes> volumes;
  std::unique_ptr<TaskPairRunner> pair; // warmThreads 2: the DRR halves' helper
  Vec3 ctCentre{0, 0, 0};
  std::unique_ptr<OverlayReader> ocr;
};

NavigationSession::NavigationSession(NavigationConfig config, std::shared_ptr<const VolumeF> ct)
    : config_(std::move(config)), ct_(std::move(ct)), prepared_(std::make_unique<Prepared>()) {
  if (config_.carm.width <= 0 || config_.carm.height <= 0 || !(config_.carm.sid > 0))
    throw InputError("navigation: the C-arm's image size and SID must be positive");
  if (config_.frame.fiducials.size() < 4)
    throw InputError("navigation: the frame definition has fewer than 4 fiducials");
  if (const std::string why = rigidTransformProblem(config_.trackerToFG, 1e-4); !why.empty())
    throw InputError("navigation: TrackerToFG is not rigid: " + why);
  if (!(config_.monitorI0 > 0) || !(config_.monitorGamma > 0))
    throw InputError("navigation: monitor i0 and gamma must be positive");
  if ((config_.tipInTool - config_.shaftInTool).norm() < 1e-9)
    throw InputError("navigation: tool tip and shaft point coincide");
  if (config_.fusedRegistrations < 1)
    throw InputError("navigation: fusedRegistrations must be >= 1 (1: the latest registration alone)");
  if (config_.warmThreads < 0 || config_.warmThreads > 2)
    throw InputError("navigation: warm registration threads must be 1 or 2 (0: by the machine's cores)");
  config_.warmThreads = resolvedWarmThreads(config_.warmThreads);
  config_.registration.threads = 1;
  worker_ = std::thread([this] { work(); });
}

NavigationSession::~NavigationSession() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    if (runningCancel_) runningCancel_->cancel();
  }
  cv_.notify_all();
  worker_.join();
}

cv::Mat NavigationSession::conditionFrame(const cv::Mat& image) const {
  return readMonitorInput(grey(image), config_.layout ? &*config_.layout : nullptr, config_.carm,
                          MonitorIntensity{config_.monitorI0, config_.monitorGamma, false}, nullptr)
      .lineIntegral;
}

bool NavigationSession::onFrame(const MonitorFrame& frame) {
  if (frame.image.empty()) return false;
  cv::Mat thumb;
  cv::resize(grey(frame.image), thumb, cv::Size(64, 64), 0, 0, cv::INTER_AREA);
  thumb.convertTo(thumb, CV_32F);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!lastThumb_.empty()) {
    const cv::Mat changed = cv::abs(thumb - lastThumb_) > config_.newShotGreyLevels;
    if (cv::countNonZero(changed) <= config_.newShotFraction * double(changed.total())) return false;
  }
  lastThumb_ = thumb;
  auto job = std::make_unique<Job>();
  job->frame = frame;
  job->index = shotCount_++;
  // The reference sensor at the shot's moment, matched by the sender's timestamps.
  const TrackerSample* best = nullptr;
  for (const auto& r : referenceHistory_)
    if (!best || std::abs(r.senderTime + config_.trackerTimeOffset - frame.senderTime) <
                     std::abs(best->senderTime + config_.trackerTimeOffset - frame.senderTime))
      best = &r;
  if (best) job->reference = best->toolToTracker;
  // A newer shot makes a running warm registration moot. A cold one (no good registration
  // yet) is left to finish: the newer shot then starts warm from its result, where cancelling
  // it would start cold from init.json again, and shots closer than a cold registration's
  // time would never be registered.
  if (runningCancel_ && lastGoodPatientToFG_) runningCancel_->cancel();
  pending_ = std::move(job);
  cv_.notify_all();
  return true;
}

void NavigationSession::onReferenceSample(const TrackerSample& sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  referenceHistory_.push_back(sample);
  if (referenceHistory_.size() > 256)
    referenceHistory_.erase(referenceHistory_.begin(), referenceHistory_.begin() + 128);
}

NavigationState NavigationSession::compute(const TrackerSample& s,
                                           const std::shared_ptr<const Calibration>& cal) const {
  NavigationState st;
  st.haveTool = true;
  st.toolSenderTime = s.senderTime;
  if (!s.status.empty() && s.status != "OK") st.flags.push_back("tool_not_ok");
  if (!cal) {
    st.flags.push_back("no_shot");
    return st;
  }
  st.haveCalibration = true;
  st.shot = cal->shot;
  st.frameSenderTime = cal->frameSenderTime;
  st.P = cal->P;
  st.eq1 = projectTool(cal->P, config_.trackerToFG, s.toolToTracker, config_.tipInTool, config_.shaftInTool);
  st.eq2 = toolInPatient(toolToPatient(cal->patientToSource, cal->FGToSource, config_.trackerToFG, s.toolToTracker),
                         config_.tipInTool, config_.shaftInTool, config_.target);
  st.planes = reslicePlanesThroughTip(st.eq2.tip, st.eq2.direction);
  for (const auto& f : cal->flags) addFlag(st.flags, f);
  return st;
}

NavigationState NavigationSession::onToolSample(const TrackerSample& sample) {
  std::shared_ptr<const Calibration> cal;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cal = calibration_;
  }
  NavigationState st = compute(sample, cal); // outside the lock: the worker never waits on it
  std::sort(st.flags.begin(), st.flags.end());
  std::lock_guard<std::mutex> lock(mutex_);
  lastTool_ = sample;
  last_ = st;
  return st;
}

NavigationState NavigationSession::state(NavClock::time_point now) const {
  std::lock_guard<std::mutex> lock(mutex_);
  NavigationState st = last_;
  if (lastTool_ && calibration_ && (!last_.haveCalibration || last_.shot != calibration_->shot))
    st = compute(*lastTool_, calibration_);
  if (!lastTool_) addFlag(st.flags, "no_tool");
  else if (seconds(now - lastTool_->received) > config_.staleSeconds) addFlag(st.flags, "stale_tool");
  if (!calibration_) addFlag(st.flags, "no_shot");
  std::sort(st.flags.begin(), st.flags.end());
  return st;
}

cv::Mat NavigationSession::shotImage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return calibration_ ? calibration_->image : cv::Mat();
}

std::vector<ShotReport> NavigationSession::shotReports() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return reports_;
}

bool NavigationSession::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return busy_ || pending_;
}

bool NavigationSession::waitIdle(double timeoutSeconds) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, std::chrono::duration<double>(timeoutSeconds), [this] { return !pending_ && !busy_; });
}

void NavigationSession::work() {
  for (;;) {
    std::unique_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || pending_; });
      if (stop_) return;
      job = std::move(pending_);
      busy_ = true;
      runningCancel_ = job->cancel;
    }
    try {
      processShot(*job);
    } catch (const std::exception& e) {
      ShotReport r;
      r.index = job->index;
      r.senderTime = job->frame.senderTime;
      r.flags.push_back("shot_failed");
      r.notes.push_back(e.what());
      std::lock_guard<std::mutex> lock(mutex_);
      reports_.push_back(r);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
      runningCancel_.reset();
    }
    cv_.notify_all();
  }
}

void NavigationSession::processShot(Job& job) {
  const double cpu0 = cpuSeconds(CLOCK_THREAD_CPUTIME_ID), processCpu0 = cpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
  ShotReport rep;
  rep.index = job.index;
  rep.senderTime = job.frame.senderTime;
  rep.referenceToTracker = job.reference;
  const RunControl control{{}, job.cancel};

  CArmSpec carm = config_.carm;
  // The crop, the overlay's SID and the line integrals: the conditioning's first steps
  // (Conditioning/MonitorConditioning.h), shared with mtfn condition.
  if (config_.layout && !prepared_->ocr) prepared_->ocr = std::make_unique<OverlayReader>();
  const MonitorInput input =
      readMonitorInput(grey(job.frame.image), config_.layout ? &*config_.layout : nullptr, carm,
                       MonitorIntensity{config_.monitorI0, config_.monitorGamma, false}, prepared_->ocr.get());
  if (config_.layout) {
    if (input.sidRead && input.reading.sidMm) { // read from this frame, not held from an earlier one
      rep.sidReadMm = *input.reading.sidMm;
      carm.sid = *input.reading.sidMm;
    } else {
      rep.notes.push_back("SID not read from the monitor: the configured " + std::to_string(carm.sid) + " mm kept");
    }
  }
  const cv::Mat L = input.lineIntegral;
  if (L.cols != carm.width || L.rows != carm.height)
    throw InputError("the fluoro image is " + std::to_string(L.cols) + "x" + std::to_string(L.rows) +
                     " px, the C-arm says " + std::to_string(carm.width) + "x" + std::to_string(carm.height));
  const CArmCamera camera = carm.camera();

  std::shared_ptr<const Calibration> previous;
  std::optional<Mat4> lastGood;
  std::vector<double> goodCosts;
  std::optional<Mat4> lastReference;
  std::vector<Mat4> stillEstimates;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    previous = calibration_;
    lastGood = lastGoodPatientToFG_;
    goodCosts = goodCosts_;
    lastReference = lastShotReference_;
    stillEstimates = stillEstimates_;
  }
  rep.patientToFGInUse = lastGood.value_or(config_.initialPatientToFG);
  rep.fusedCount = int(stillEstimates.size());
  auto cal = std::make_shared<Calibration>();
  cal->shot = job.index;
  cal->frameSenderTime = job.frame.senderTime;
  cal->image = L;
  auto publish = [&](const std::shared_ptr<Calibration>& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    calibration_ = c;
  };
  auto finish = [&] {
    rep.shotToReadySeconds = seconds(NavClock::now() - job.frame.received);
    rep.cpuSeconds = cpuSeconds(CLOCK_THREAD_CPUTIME_ID) - cpu0;
    rep.processCpuSeconds = cpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - processCpu0;
    std::lock_guard<std::mutex> lock(mutex_);
    reports_.push_back(rep);
  };

  // The frame against the tracker: the reference sensor rides on the frame.
  if (lastReference && job.reference) {
    const auto [deg, mm] = rigidDifference(*lastReference, *job.reference);
    if (deg > config_.referenceMovedDeg || mm > config_.referenceMovedMm) {
      addFlag(rep.flags, "frame_or_patient_moved");
      rep.notes.push_back("ReferenceToTracker moved " + std::to_string(mm) + " mm, " + std::to_string(deg) +
                          " deg since the last shot");
    }
  }

  // The C-arm pose from the fiducials.
  CArmPoseOptions po;
  po.threads = 1;
  if (previous) po.priorFGToSource = previous->FGToSource;
  std::optional<CArmPoseEstimate> pose;
  const auto tp = NavClock::now();
  for (int attempt = 0; attempt < 2 && !pose; ++attempt) {
    try {
      pose = estimateCArmPose(L, camera, config_.frame, po, cv::Mat(), control);
    } catch (const std::exception& e) { // ProcessingError: too few fiducials; InputError: a mirrored image
      if (!po.priorFGToSource) rep.notes.push_back(std::string("pose: ") + e.what());
      po.priorFGToSource.reset(); // a C-arm move beyond the prior's reach: once more without it
      if (attempt == 0 && previous) continue;
      break;
    }
  }
  rep.poseSeconds = seconds(NavClock::now() - tp);
  if (job.cancel.cancelled() || (pose && pose->cancelled)) {
    rep.cancelled = true;
    finish();
    return;
  }
  if (!pose) {
    // Keep navigating on the last good calibration, over the new image, with the flag shown.
    addFlag(rep.flags, "missing_fiducials");
    if (previous) {
      *cal = *previous;
      cal->shot = job.index;
      cal->frameSenderTime = job.frame.senderTime;
      cal->image = L;
      cal->flags = rep.flags;
      publish(cal);
    }
    finish();
    return;
  }
  rep.poseOk = true;
  rep.fiducials = int(pose->fiducialIds.size());
  rep.pnpRmsPx = pose->pnpRmsPx;
  for (const auto& f : pose->flags)
    if (f == "low_fiducial_count") addFlag(rep.flags, "missing_fiducials");
  rep.P = config_.pnpProjection ? camera.projectionMatrix(pose->FGToSource) : pose->projection(camera);
  rep.FGToSource = pose->FGToSource;
  cal->P = rep.P;
  cal->FGToSource = rep.FGToSource;
  const Mat4 carried = lastGood.value_or(config_.initialPatientToFG);
  cal->patientToSource = cal->FGToSource * carried; // the patient still: valid until the registration says otherwise
  cal->flags = rep.flags;
  if (ct_) addFlag(cal->flags, "registration_pending");
  publish(cal);

  if (ct_) {
    if (!prepared_->volumes) {
      prepared_->volumes.emplace(prepareLevelVolumes(*ct_, carm, config_.registration, 1));
      prepared_->ctCentre = ct_->center();
    }
    FluoroCTRegistrationOptions ro = config_.registration;
    ro.threads = 1;
    ro.mask = frameMask(config_.frame, camera, cal->FGToSource);
    rep.warmStart = bool(lastGood);
    if (rep.warmStart) {
      if (config_.warmThreads == 2) {
        if (!prepared_->pair) prepared_->pair = std::make_unique<TaskPairRunner>();
        TaskPairRunner* pair = prepared_->pair.get();
        ro.fineCastPair = [pair](const std::function<void()>& a, const std::function<void()>& b) { pair->run(a, b); };
      }
      ro.runCoarse = false;
      ro.fineHalfWidth = config_.warmHalfWidth;
      ro.fineMaxEvaluations = config_.warmMaxEvaluations;
    }
    const auto tr = NavClock::now();
    FluoroCTRegistrationResult r;
    try {
      r = registerFluoroToCT(L, *prepared_->volumes, prepared_->ctCentre, cal->patientToSource, ro, control);
    } catch (const std::exception& e) {
      // Navigation goes on with the carried patient pose, flagged.
      addFlag(rep.flags, "registration_failed");
      rep.notes.push_back(std::string("registration: ") + e.what());
      auto next = std::make_shared<Calibration>(*cal);
      next->flags = rep.flags;
      rep.patientToSource = next->patientToSource;
      publish(next);
      finish();
      return;
    }
    rep.seconds = seconds(NavClock::now() - tr);
    if (r.cancelled || job.cancel.cancelled()) {
      rep.cancelled = true;
      finish();
      return;
    }
    rep.cost = r.cost;
    rep.evaluations = r.evaluations();
    rep.registered = true;
    std::string why;
    const bool suspect = registrationCostSuspect(r.cost, goodCosts, config_, &why);
    if (suspect) rep.notes.push_back(why);
    auto next = std::make_shared<Calibration>(*cal);
    next->flags = rep.flags;
    if (suspect) {
      addFlag(rep.flags, "registration_suspect");
      next->flags = rep.flags; // the carried patient pose stays in use
    } else {
      const Mat4 patientToFG = invertRigid(cal->FGToSource) * r.patientToSource;
      if (lastGood) {
        const auto [deg, mm] = rigidDifference(*lastGood, patientToFG);
        if (deg > config_.patientMovedDeg || mm > config_.patientMovedMm) {
          addFlag(rep.flags, "frame_or_patient_moved");
          rep.notes.push_back("the patient moved " + std::to_string(mm) + " mm, " + std::to_string(deg) +
                              " deg against the frame");
          stillEstimates.clear(); // the earlier shots show the patient where it was
        }
      }
      stillEstimates.push_back(patientToFG);
      if (int(stillEstimates.size()) > config_.fusedRegistrations)
        stillEstimates.erase(stillEstimates.begin(), stillEstimates.end() - std::ptrdiff_t(config_.fusedRegistrations));
      rep.patientToFGInUse = meanRigid(stillEstimates);
      rep.fusedCount = int(stillEstimates.size());
      // Eq. 2 needs only T_Patient^FG = (T_FG^Source)^-1 T_Patient^Source: this shot's
      // source frame with the fused patient pose.
      next->patientToSource = cal->FGToSource * rep.patientToFGInUse;
      next->flags = rep.flags;
      std::lock_guard<std::mutex> lock(mutex_);
      goodCosts_.push_back(r.cost);
      lastGoodPatientToFG_ = rep.patientToFGInUse;
      stillEstimates_ = stillEstimates;
    }
    rep.patientToSource = suspect ? next->patientToSource : r.patientToSource; // the registration's own
    publish(next);
  } else {
    rep.patientToSource = cal->patientToSource;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (job.reference) lastShotReference_ = job.reference;
  }
  finish();
}

} // namespace mtfn

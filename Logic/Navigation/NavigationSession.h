#pragma once
// The headless navigation session (Docs/Navigation.md): monitor frames and tracker samples
// in, as plain values with their timestamps; the 2D roadmap (Eq. 1), the tool in the CT
// (Eq. 2), the reslice planes through its tip and the distance to a target out, with the
// flags that say how far to trust them. No network types: a thin adapter at the network's
// edge (Logic/OpenIGTLink/NavigationFeed.h) polls the receiver and calls onFrame /
// onToolSample / onReferenceSample.
//
// Threads: the caller's loop calls onFrame, onToolSample, onReferenceSample and state();
// one background worker estimates the C-arm pose of each new shot and registers it to the
// CT (one core), so the loop never waits for either. A newer shot cancels a running warm
// registration; the first (cold) one is left to finish and the newer shot, queued, then
// starts warm from it.
#include "Case/CaseData.h"
#include "Core/Cancellation.h"
#include "Monitor/MonitorLayout.h"
#include "Navigation/ReslicePlanes.h"
#include "Navigation/ToolPose.h"
#include "Navigation/ToolProjection.h"
#include "Registration/FluoroCTRegistration.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace mtfn {

using NavClock = std::chrono::steady_clock;

/// One monitor frame as grabbed: 8-bit grey (or BGR), the sender's timestamp (Plus, s) and
/// the local monotonic time it arrived.
struct MonitorFrame {
  cv::Mat image;
  double senderTime = 0;
  NavClock::time_point received;
};

/// One tracker sample: ToolToTracker (T_Tool^MT, mm), Plus's tool status ("" when the sender
/// does not say), the sender's timestamp (s) and the local arrival time.
struct TrackerSample {
  Mat4 toolToTracker = Mat4::Identity();
  std::string status;
  double senderTime = 0;
  NavClock::time_point received;
};

struct NavigationConfig {
  CArmSpec carm; ///< the fluoro image's geometry (after the layout's crop); SID re-read when a layout is given
  FrameDefinition frame;
  Mat4 trackerToFG = Mat4::Identity();            ///< T_MT^FG, the tracker calibration
  Mat4 initialPatientToFG = Mat4::Identity();     ///< the registration's first start (init.json)
  Vec3 tipInTool{0, 0, 0}, shaftInTool{0, 0, 50}; ///< tool frame, mm (NeedleTipToNeedle)
  std::optional<Vec3> target;                     ///< planned target, Patient mm
  /// Monitor grey v -> line integral: L = -ln(v / i0) / gamma (gamma 1: a linear display).
  double monitorI0 = 255, monitorGamma = 1;
  std::optional<MonitorLayout> layout; ///< crop the fluoro region and read the SID by OCR
  /// Eq. 1 through K [R|t] of the PnP pose instead of the DLT's P: less error for a tip far
  /// above the frame when the SID is trusted; the DLT absorbs a misread SID
  /// (Docs/Experiments-Pose.md "Virtual augmentation").
  bool pnpProjection = false;
  /// A frame is a new shot when more than newShotFraction of its 64 x 64 thumbnail's pixels
  /// differ from the last shot's by more than newShotGreyLevels (a grabber's noise stays below;
  /// a new exposure, even of a thin object, moves edges).
  double newShotGreyLevels = 3, newShotFraction = 0.005;
  double staleSeconds = 0.5;    ///< no tool sample for longer: "stale_tool"
  double trackerTimeOffset = 0; ///< s added to tracker timestamps to compare them with the image's
  /// ReferenceToTracker moving between shots by more than this: "frame_or_patient_moved".
  double referenceMovedMm = 2, referenceMovedDeg = 1;
  /// The patient pose in FG (T_Patient^FG) of a new registration differing from the last good
  /// one by more than this, or the new shot's fiducials off the last pose's projection
  /// while the C-arm reads unchanged: "frame_or_patient_moved".
  double patientMovedMm = 3, patientMovedDeg = 2;
  /// The patient pose in the frame that Eq. 2 uses (T_Patient^FG; Eq. 2 needs nothing else
  /// of a shot): the mean of the last fusedRegistrations good registrations since the
  /// patient last moved (1: the latest alone). One view fixes the pose across the beam to a
  /// fraction of a pixel but along it only to tenths of a mm, and its PnP pose (T_FG^Source)
  /// adds its own error there: ~0.5 mm at the target on the simulated AP shot, which the
  /// registration study's metrics (of T_Patient^Source) never see. The shots of a still
  /// patient err independently, so their mean is closer (Docs/Navigation.md "Accuracy").
  int fusedRegistrations = 8;
  /// A registration is suspect when its cost exceeds the absolute threshold, or this
  /// patient's earlier good costs' median by more than max(suspectMinMargin, suspectMads x MAD).
  double suspectAbsoluteCost = 0.35, suspectMinMargin = 0.05, suspectMads = 4;
  /// The cold registration's options; its threads are forced to 1 (a cold registration
  /// takes seconds: the loop keeps its core).
  FluoroCTRegistrationOptions registration;
  /// A warm start (a good earlier result exists): stage 1 skipped, stage 2's box narrowed to this.
  Vec6 warmHalfWidth = (Vec6() << 6 * M_PI / 180, 6 * M_PI / 180, 6 * M_PI / 180, 6, 6, 10).finished();
  long warmMaxEvaluations = 150;
  /// Threads of a warm registration: 1, or 2 to cast each DRR in two halves, one on the
  /// worker, one on a persistent helper (TaskPairRunner); 0 (default): 2 on a machine with
  /// at least 3 cores (the loop's, the worker's and the helper's), else 1. A warm shot is
  /// 30-50 level-4 evaluations of ~10 ms each whatever its box or cap (fewer, or a coarser
  /// level, cost accuracy: Docs/Navigation.md "Warm re-registration"), so only a second core
  /// brings it toward 0.3 s; on the 2-core development box, whose second core other jobs
  /// hold, the split measured no faster than one thread.
  int warmThreads = 0;
};

/// NavigationConfig::warmThreads as the session runs it: 0 becomes 2 on a machine with at
/// least 3 cores, else 1.
int resolvedWarmThreads(int requested);

/// Whether a registration's final cost is suspect: above the absolute threshold, or (with at
/// least two earlier good registrations of this patient) above their median by more than
/// max(suspectMinMargin, suspectMads x their median absolute deviation). `why` gets the reason.
bool registrationCostSuspect(double cost, const std::vector<double>& goodCosts, const NavigationConfig& config,
                             std::string* why = nullptr);

/// What the worker made of one shot.
struct ShotReport {
  int index = 0;
  double senderTime = 0;
  std::optional<double> sidReadMm; ///< OCR, when a layout is given and the read is valid
  int fiducials = 0;
  double pnpRmsPx = 0;
  bool poseOk = false;
  Mat34 P = Mat34::Zero();
  Mat4 FGToSource = Mat4::Identity();
  bool registered = false, warmStart = false, cancelled = false;
  Mat4 patientToSource = Mat4::Identity(); ///< the registration's, or FGToSource x last good PatientToFG
  /// T_Patient^FG in use after this shot (Eq. 2): the mean over the still patient's good
  /// registrations (NavigationConfig::fusedRegistrations), and how many it averages (0: none,
  /// the carried or initial pose).
  Mat4 patientToFGInUse = Mat4::Identity();
  int fusedCount = 0;
  double cost = 0, seconds = 0, poseSeconds = 0;
  long evaluations = 0;
  double shotToReadySeconds = 0; ///< shot frame received -> calibration in use
  /// CPU time the worker thread spent on this shot (pose + registration), s: on a loaded
  /// machine the wall times above include waiting for a core, this does not.
  double cpuSeconds = 0;
  /// The whole process's CPU time while the worker processed this shot, s: the worker and
  /// the registration's helper threads (warmThreads), plus the little the navigation loop
  /// and the network client took meanwhile.
  double processCpuSeconds = 0;
  std::optional<Mat4> referenceToTracker; ///< matched by timestamp
  std::vector<std::string> flags, notes;
};

/// The navigation's answer for the latest tool sample.
struct NavigationState {
  bool haveCalibration = false, haveTool = false;
  int shot = -1; ///< the shot whose calibration is in use
  double toolSenderTime = 0, frameSenderTime = 0;
  ProjectedTool eq1;       ///< 2D roadmap, px of the fluoro image
  Mat34 P = Mat34::Zero(); ///< the projection Eq. 1 used: px of the fluoro image from FG mm
  ToolInPatient eq2;       ///< tip in the CT (Patient mm), direction, target distance
  std::array<ReslicePlane, 4> planes;
  std::vector<std::string> flags; ///< sorted, unique
  bool hasFlag(const std::string& f) const;
};

class NavigationSession {
public:
  /// `ct` (HU) may be null: then no intensity registration (Eq. 2 uses initialPatientToFG).
  NavigationSession(NavigationConfig config, std::shared_ptr<const VolumeF> ct);
  ~NavigationSession();
  NavigationSession(const NavigationSession&) = delete;
  NavigationSession& operator=(const NavigationSession&) = delete;

  /// A monitor frame: true when it is a new shot (then handed to the worker).
  bool onFrame(const MonitorFrame& frame);
  /// A sample of the navigated tool: updates Eq. 1, Eq. 2, planes, distance, flags.
  NavigationState onToolSample(const TrackerSample& sample);
  void onReferenceSample(const TrackerSample& sample);
  /// The latest state with the flags as of `now` (staleness).
  NavigationState state(NavClock::time_point now = NavClock::now()) const;
  /// The fluoro image of the shot in use (line integral, CV_32F), empty before the first.
  cv::Mat shotImage() const;
  std::vector<ShotReport> shotReports() const;
  /// Whether the worker is processing a shot now (pose or registration).
  bool busy() const;
  /// Waits until the worker has nothing queued or running (false on timeout).
  bool waitIdle(double timeoutSeconds) const;
  /// The monitor grey -> line integral conversion and the crop, as the worker does it.
  cv::Mat conditionFrame(const cv::Mat& image) const;

private:
  struct Calibration;
  struct Job;
  void work();
  void processShot(Job& job);
  NavigationState compute(const TrackerSample& s, const std::shared_ptr<const Calibration>& cal) const;

  NavigationConfig config_;
  std::shared_ptr<const VolumeF> ct_;
  struct Prepared;
  std::unique_ptr<Prepared> prepared_; // level volumes, built on the worker at the first shot

  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::shared_ptr<const Calibration> calibration_;
  std::unique_ptr<Job> pending_;
  bool busy_ = false, stop_ = false;
  std::optional<CancellationToken> runningCancel_;
  cv::Mat lastThumb_;
  int shotCount_ = 0;
  std::vector<TrackerSample> referenceHistory_;
  std::optional<TrackerSample> lastTool_;
  NavigationState last_;
  std::vector<ShotReport> reports_;
  std::vector<double> goodCosts_;
  std::optional<Mat4> lastGoodPatientToFG_; // the fused estimate (stillEstimates_' mean)
  std::vector<Mat4> stillEstimates_;        // good T_Patient^FG since the patient last moved, newest last
  std::optional<Mat4> lastShotReference_;
  std::thread worker_;
};

} // namespace mtfn

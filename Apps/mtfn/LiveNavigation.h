#pragma once
// One live navigation run through the OpenIGTLink client: shared by `mtfn navigate`,
// `mtfn demo` and `mtfn bench navigate` (Docs/Navigation.md). It connects to a server
// (PlusServer or `mtfn serve`), feeds the NavigationSession, and writes the pose log, the
// overlays, the reslices, the registration report, the tip-path plot and, asked to, the
// recording. With a simulated session's truth (session.json) it measures the 2D (Eq. 1)
// and 3D (Eq. 2) tip errors and the registration's error.
#include "Evaluation/TailStatistics.h"
#include "Navigation/NavigationSession.h"

#include <atomic>
#include <optional>
#include <string>
#include <vector>

namespace mtfn::cli {

/// The truth of a simulated session (session.json, format mtfn-session/1).
struct SessionTruth {
  Mat4 trackerToFG = Mat4::Identity(), patientToFG = Mat4::Identity();
  Vec3 entry{0, 0, 0}, target{0, 0, 0}; ///< CT LPS mm
  double t0 = 0, start = 0, end = 1;    ///< first timestamp; insertion start and end, s after t0
  double loopPeriod = 0;                ///< s; a replay with --loop repeats the session with this shift
  struct Shot {
    double timestamp = 0;
    Mat4 FGToSource = Mat4::Identity(), patientToSource = Mat4::Identity();
  };
  std::vector<Shot> shots; ///< ascending timestamps
  /// s after t0 within the session, a looped replay's later passes folded back.
  double sessionTime(double timestamp) const;
  /// The true tip (CT mm) at a recording timestamp.
  Vec3 tipAt(double timestamp) const;
  /// The shot on the monitor at a recording timestamp: the last one taken at or before it.
  const Shot& shotAt(double timestamp) const;
};
SessionTruth readSessionTruth(const std::string& path);

struct LiveNavigationRequest {
  std::string host = "127.0.0.1";
  int port = 18944;
  std::string image = "Image_Reference", tool = "NeedleToTracker", reference = "ReferenceToTracker";
  NavigationConfig config;
  std::shared_ptr<const VolumeF> ct; ///< HU; null: no registration (Eq. 2 on config.initialPatientToFG)
  std::string out;                   ///< folder of the outputs
  std::string record;                ///< .igs.mha of everything received; "" for none
  std::optional<SessionTruth> truth;
  double duration = 10;    ///< s, at most
  double idleStop = 0;     ///< s: stop once nothing arrived for this long after something did (0: off)
  double overlayEvery = 1; ///< s between overlay PNGs
  /// Stop after this many tool updates navigated on a settled calibration (a registered
  /// shot, no registration pending; without a CT, any shot): with a looping replay, a run
  /// that covers the path however long the first registration takes (0: off).
  int stopAfterSettled = 0;
  const std::atomic<bool>* stop = nullptr; ///< set from outside to end early (Ctrl-C)
};

struct LiveNavigationSummary {
  int toolUpdates = 0, framesPolled = 0, overlays = 0, settledUpdates = 0;
  /// Socket read complete -> Eq. 1 and Eq. 2 updated (ms): idle, and while the worker ran.
  Tail latencyMs, latencyBusyMs;
  std::vector<ShotReport> shots;
  std::vector<std::string> finalFlags, reslices;
  /// With a truth, over the tool updates whose calibration was settled (not
  /// registration_pending, a shot in use): the Eq. 2 tip (mm) and the Eq. 1 tip (px, and mm
  /// at the detector).
  Tail tipError3dMm, tipError2dPx, tipError2dMm;
  /// Eq. 1's error split (mm at the detector, over the same updates): the pose's share (the
  /// shot's P on the true tip, as if TrackerToFG were exact) and the calibration's (the
  /// shot's true camera on the tip through the calibrated TrackerToFG); and the pose's share
  /// on the roadmap experiment's needles (tips 40-140 mm above the frame within +-40 mm,
  /// Docs/Experiments-Pose.md), one value per posed shot.
  Tail tipError2dPoseMm, tipError2dCalibrationMm, roadmapGridPoseMm;
  uint64_t connects = 0, badCrc = 0, malformed = 0, messages = 0;
  size_t recordedMessages = 0;
  std::string poseLog, report, plot;
};

/// Runs until `duration`, `idleStop` or `stop`; writes OUT/pose_log.csv, OUT/overlays/,
/// OUT/reslices/, OUT/registration_report.json, OUT/tip_path.png (and the recording).
LiveNavigationSummary navigateLive(const LiveNavigationRequest& request);

} // namespace mtfn::cli

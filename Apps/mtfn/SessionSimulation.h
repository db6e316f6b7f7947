#pragma once
// Simulating a recorded navigation session into a folder: shared by `mtfn simulate-session`,
// `mtfn demo` and `mtfn bench navigate` (Docs/OpenIGTLink.md, Docs/Navigation.md). The folder
// holds everything `mtfn navigate` needs besides the server: the recording for `mtfn serve`,
// the tracker calibration made as in the room (the stylus on the pyramid's spheres), the
// monitor's C-arm geometry, the frame, the registration's start, the CT link and the truth.
#include "Calibration/TrackerCalibration.h"
#include "Case/CaseData.h"
#include "Volume/Volume.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mtfn::cli {

struct SessionRequest {
  std::string ctPath; ///< the patient CT (HU) file; linked from the folder, never copied
  std::string outDir;
  FrameDefinition frame;
  std::string framePath;                                  ///< where `frame` came from (provenance)
  double duration = 8, trackerRate = 40, monitorFps = 10; ///< s, Hz, frames per second
  double sid = 1000, sod = 600, pixelSpacing = 0.29, photons = 2000;
  double insertStart = 1, insertEnd = -1; ///< s; insertEnd < 0: duration - 1
  int size = 1017;                        ///< monitor width = height, px (`mtfn simulate`'s detector)
  std::vector<double> shots{0.0, 4.0};    ///< X-ray shot times, s
  /// C-arm primary angle of each shot, deg; empty: primary + k x shotStep for shot k.
  std::vector<double> shotPrimary;
  double primary = 0, secondary = 0, shotStep = 8;
  std::optional<Vec3> entry, target; ///< CT LPS mm; defaults: target + (30, -60, 20), the CT centre
  std::uint64_t seed = 1;
  /// The tracker calibration: a stylus tip on each pyramid sphere, in tracker coordinates,
  /// with this much Gaussian noise per axis (mm, an Aurora's static jitter is ~0.1-0.3 mm).
  PyramidDefinition pyramid;
  double digitiserNoiseMm = 0.25;
  /// A CT of the pyramid on the frame: the spheres' FG positions are then located in it,
  /// as `mtfn calibrate-tracker` does; empty: the pyramid definition's nominal positions.
  std::string pyramidCtPath;
  int threads = 0; ///< rendering; 0 = all cores
  /// An evaluation case already rendered of this CT (e.g. the demo's case_ap) to use as the
  /// first shot instead of rendering it again: its geometry must be the request's, its
  /// fluoro the detector's counts (fluoro.png).
  std::string firstShotCase;
};

struct SessionSummary {
  std::string recording, truth, calibration, carm, frame, init, ct, tips; ///< paths written
  int frames = 0, images = 0;
  std::vector<double> shotPrimary;
  std::vector<int> fiducialsInView;
  Vec3 entry{0, 0, 0}, target{0, 0, 0};
  double monitorGamma = 1;
  Mat4 trueTrackerToFG = Mat4::Identity();
  TrackerCalibrationResult calibrationFit;
  double calibrationErrorAtTargetMm = 0; ///< |estimated - true TrackerToFG| applied at the target, mm
  /// `mtfn navigate` arguments that navigate this session (without --host/--port/--out).
  std::vector<std::string> navigateArguments;
};

/// Render the shots, write the recording, the calibration and the navigation inputs.
/// `ct` is the already loaded volume of ctPath. InputError for inconsistent requests.
SessionSummary simulateSession(const SessionRequest& request, const VolumeF& ct);

/// The simulated room's tracker placement T_MT^FG: the Aurora's tracker frame seen from the
/// mounting frame (the FG under the frame's centre, turned 12 degrees about z).
Mat4 simulatedTrackerToFG();

/// The monitor's display gamma of a simulated session: v = 255 (counts / photons)^gamma.
constexpr double kSessionMonitorGamma = 0.25;

} // namespace mtfn::cli

#pragma once
// A grabbed monitor frame made ready for the engine (Docs/Decomposition.md "Using it"):
// the fluoroscopic region cropped, the overlay's SID and angles read into the C-arm, the
// crop mapped to line integrals; then (conditionMonitorFrame) the C-arm pose on the raw
// crop, the angles read checked against it, the decomposition seeded by the pose, and the
// fiducials detected on its residual. Plain values in and out: the caller reads and writes
// the files (mtfn condition) or feeds frames live (Navigation/NavigationSession).
#include "Case/CaseData.h"
#include "Core/StepTimer.h"
#include "Decomposition/FluoroDecomposition.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/OverlayReader.h"
#include "Pose/CArmPoseEstimator.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// How the monitor's grey values (0..255) map to line integrals: L = -ln(I / I0) / gamma,
/// I the grey (attenuation dark) or I0 - grey (attenuation bright), clamped to
/// [1e-3 I0, I0] so the logarithm stays finite.
struct MonitorIntensity {
  std::optional<double> i0 = 255.0; ///< absent: the crop's maximum
  double gamma = 1;
  bool attenuatingBright = false;
};

/// The intensity mapping carm.json states for a monitor: its polarity and I0 when it is
/// in the display domain, else a dark-attenuating picture with I0 = 255.
MonitorIntensity monitorIntensityFor(const CArmSpec& carm);

/// The crop of a monitor frame in line integrals, with what the overlay said.
struct MonitorInput {
  MonitorCrop crop;       ///< the whole frame when no layout was given
  MonitorReading reading; ///< empty when no reader was given
  /// The SID field was read validly from this frame (not held from an earlier one).
  bool sidRead = false;
  /// The C-arm given, with the SID read (when read validly or held) and, where it differs,
  /// the crop's size (its principal point then reset to the centre); the angles are set
  /// only after the pose's cross-check (conditionMonitorFrame).
  CArmSpec carm;
  /// CV_32F, the crop's size; outside an image intensifier's circle the field's median
  /// (so no edge is decomposed or detected there).
  cv::Mat lineIntegral;
  std::vector<std::string> flags; ///< "crop:<flag>" and the reading's "<field>:<flag>"
  std::vector<std::string> notes; ///< what was replaced or kept, in words
  std::vector<StepTime> timing;   ///< "crop", "ocr", "line integral"
};

/// Crop (the layout's fluoro_region, else found) and read the overlay (when `reader` is
/// given) of a grabbed 8- or 16-bit grey or BGR frame. `layout` null: the whole frame is the
/// picture and nothing is read. Throws ProcessingError naming the crop's flags when there
/// is no fluoroscopic region, InputError for an empty or unsupported frame.
MonitorInput readMonitorInput(const cv::Mat& monitor, const MonitorLayout* layout, const CArmSpec& carm,
                              const MonitorIntensity& intensity, OverlayReader* reader);

struct ConditioningOptions {
  int threads = 0; ///< 0 = all cores; the result does not depend on it
};

struct ConditionedFrame {
  MonitorInput input;
  /// The PnP pose T_FG^Source on the raw crop (absent: too few fiducials, see notes).
  std::optional<CArmPoseEstimate> pose;
  FluoroDecomposition decomposition;        ///< seeded by the pose's projections, else by detection
  std::vector<FiducialDetection> fiducials; ///< detected on the residual
  /// The input's flags and "decomposition:<flag>"; notes likewise (the cross-check's refusals).
  std::vector<std::string> flags, notes;
  /// Every step's wall and CPU ms: "crop", "ocr", "line integral", "pose", "decomposition",
  /// "detect on residual".
  std::vector<StepTime> timing;
  /// The SID or an angle not read validly, or a fiducial inpainted, or none found: the
  /// frame is usable but the caller must say so (mtfn condition exits 4).
  bool flagged() const;
};

/// The whole chain on one grabbed frame. `reader` is long-lived (one per thread): a region
/// whose pixels did not change is not read again.
ConditionedFrame conditionMonitorFrame(const cv::Mat& monitor, const MonitorLayout& layout, const CArmSpec& carm,
                                       const FrameDefinition& frame, OverlayReader& reader,
                                       const ConditioningOptions& options = {});

} // namespace mtfn

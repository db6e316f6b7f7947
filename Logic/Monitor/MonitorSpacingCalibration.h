#pragma once
// The monitor-pixel spacing of a C-arm in one zoom mode: how many mm at the detector plane one
// pixel of the grabbed monitor picture spans. A grabbed frame has lost the detector's pixel
// grid (the monitor scales the picture), so it is calibrated once per C-arm and zoom mode
// from a frame that shows the mounting frame's fiducials at a known SID: the DLT of the
// matched fiducials gives the focal length in monitor pixels, f = SID / spacing
// (Pose/CArmPoseEstimator.h), and the result goes into carm.json (Docs/Monitor.md).
#include "Case/CaseData.h"
#include "Pose/CArmPoseEstimator.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace mtfn {

struct MonitorSpacingOptions {
  /// First guess, mm per monitor px (it sets the expected fiducial sizes of the first
  /// detection); 0: a 300 mm field across the picture's larger side.
  double initialSpacingMm = 0;
  int iterations = 3; ///< detection + DLT rounds, each with the spacing of the one before
  CArmPoseOptions pose;
};

struct MonitorSpacingCalibration {
  Vec2 pixelSpacing{0, 0}; ///< mm per monitor px at the detector plane (u, v)
  /// The DLT-implied SID's jackknife standard deviation over the SID (the spacing's relative
  /// uncertainty); infinity when unknown (fewer than 7 fiducials).
  double relativeSd = 0;
  int fiducials = 0;              ///< matched fiducials of the last round
  double dltRmsPx = 0;            ///< the DLT's reprojection RMS, monitor px
  Vec2 principalPoint{0, 0};      ///< the DLT's, monitor px of the picture (reported; one view fixes it poorly)
  std::vector<std::string> notes; ///< the pose estimator's notes and flags of the last round
};

/// Calibrate from the fluoroscopic picture of a grabbed frame as a line-integral image
/// (CV_32F, -ln(I / I0); Case/FluoroDomain.h maps a display picture) and the SID shown while
/// it was taken (mm). ProcessingError when the fiducials cannot define a DLT (fewer than 6
/// matched, or all in one plane); InputError for a non-positive SID or an empty picture.
MonitorSpacingCalibration calibrateMonitorPixelSpacing(const cv::Mat& lineIntegral, double sidMm,
                                                       const FrameDefinition& frame,
                                                       const MonitorSpacingOptions& options = {});

/// carm.json of the grabbed picture: its size, the calibrated spacing, the SID, display
/// intensities (attenuating dark), the principal point at the picture's centre.
CArmSpec monitorCArm(const MonitorSpacingCalibration& calibration, cv::Size picture, double sidMm);

} // namespace mtfn

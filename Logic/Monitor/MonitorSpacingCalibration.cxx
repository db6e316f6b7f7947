#include "Monitor/MonitorSpacingCalibration.h"

#include "Core/Error.h"

#include <cmath>
#include <map>

namespace mtfn {

MonitorSpacingCalibration calibrateMonitorPixelSpacing(const cv::Mat& lineIntegral, double sidMm,
                                                       const FrameDefinition& frame,
                                                       const MonitorSpacingOptions& options) {
  if (!(sidMm > 0) || !std::isfinite(sidMm))
    throw InputError("monitor spacing calibration: the SID must be a positive number of mm");
  if (lineIntegral.empty() || lineIntegral.type() != CV_32F)
    throw InputError("monitor spacing calibration: the picture must be a non-empty CV_32F line-integral image");
  if (options.iterations < 1) throw InputError("monitor spacing calibration: iterations must be >= 1");
  std::map<int, Vec3> centreOf;
  for (const Fiducial& f : frame.fiducials) centreOf[f.id] = f.center;
  const int w = lineIntegral.cols, h = lineIntegral.rows;
  Vec2 spacing = Vec2::Constant(options.initialSpacingMm > 0 ? options.initialSpacingMm : 300.0 / std::max(w, h));
  MonitorSpacingCalibration out;
  for (int round = 0; round < options.iterations; ++round) {
    const CArmCamera cam(w, h, sidMm, spacing);
    const CArmPoseEstimate e = estimateCArmPose(lineIntegral, cam, frame, options.pose);
    if (!e.dlt || !e.dltCamera)
      throw ProcessingError("monitor spacing calibration: " + std::to_string(e.fiducialIds.size()) +
                            " fiducials matched, too few (or all in one layer) for a DLT; the frame must show "
                            "both layers of the mounting frame");
    const Mat3& K = e.dltCamera->K;
    // f = SID / spacing, per axis: a monitor may scale the picture unequally.
    const Vec2 next(sidMm / K(0, 0), sidMm / K(1, 1));
    out.pixelSpacing = next;
    out.principalPoint = Vec2(K(0, 2), K(1, 2));
    out.fiducials = static_cast<int>(e.fiducialIds.size());
    out.dltRmsPx = e.dlt->rmsPx;
    out.notes = e.notes;
    for (const std::string& f : e.flags) out.notes.push_back("flag: " + f);
    std::vector<Vec3> X;
    for (int id : e.fiducialIds) X.push_back(centreOf.at(id));
    const DltSid js = dltImpliedSid(e.uv, X, next);
    out.relativeSd = std::isfinite(js.sdMm) ? js.sdMm / sidMm : std::numeric_limits<double>::infinity();
    const bool settled = (next - spacing).cwiseAbs().maxCoeff() < 1e-4 * spacing.maxCoeff();
    spacing = next;
    if (settled) break;
  }
  return out;
}

CArmSpec monitorCArm(const MonitorSpacingCalibration& calibration, cv::Size picture, double sidMm) {
  CArmSpec c;
  c.width = picture.width;
  c.height = picture.height;
  c.pixelSpacing = calibration.pixelSpacing;
  c.sid = sidMm;
  c.intensity = CArmSpec::Intensity::Display;
  c.polarity = CArmSpec::Polarity::AttenuatingDark;
  return c;
}

} // namespace mtfn

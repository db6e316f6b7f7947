#include "Conditioning/MonitorConditioning.h"

#include "Core/Error.h"
#include "Monitor/ReadingCrossCheck.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

bool hasFlag(const std::vector<std::string>& flags, const std::string& f) {
  return std::find(flags.begin(), flags.end(), f) != flags.end();
}

/// -ln(I / I0) / gamma of a grey crop (CV_32F), as Case/FluoroDomain's toLineIntegral maps
/// a display image (the same clamp), with the monitor's gamma.
cv::Mat monitorLineIntegral(const cv::Mat& grey, const MonitorIntensity& m) {
  double i0 = 0;
  if (m.i0) i0 = *m.i0;
  else cv::minMaxLoc(grey, nullptr, &i0);
  if (!(i0 > 0)) throw InputError("monitor: I0 is not positive (an all-black crop with i0 \"max\"?)");
  if (!(m.gamma > 0)) throw InputError("monitor: the gamma must be positive");
  cv::Mat I = m.attenuatingBright ? cv::Mat(i0 - grey) : grey.clone();
  cv::max(I, std::min(0.5, 1e-3 * i0), I);
  cv::min(I, i0, I);
  cv::Mat L;
  cv::log(I, L);
  // -ln(I / I0) / gamma = (ln I0 - ln I) / gamma
  L.convertTo(L, CV_32F, -1.0 / m.gamma, std::log(i0) / m.gamma);
  return L;
}

} // namespace

MonitorIntensity monitorIntensityFor(const CArmSpec& carm) {
  MonitorIntensity m;
  if (carm.intensity == CArmSpec::Intensity::Display) {
    m.i0 = carm.i0;
    m.attenuatingBright = carm.polarity == CArmSpec::Polarity::AttenuatingBright;
  }
  return m;
}

MonitorInput readMonitorInput(const cv::Mat& monitor, const MonitorLayout* layout, const CArmSpec& carm,
                              const MonitorIntensity& intensity, OverlayReader* reader) {
  MonitorInput in;
  StepTimer timer;
  if (layout) {
    in.crop = cropForLayout(monitor, *layout);
  } else {
    if (monitor.empty()) throw InputError("the monitor frame is empty");
    in.crop.found = true;
    in.crop.rect = {0, 0, monitor.cols, monitor.rows};
    in.crop.mask = cv::Mat(monitor.size(), CV_8U, cv::Scalar(255));
  }
  if (!in.crop.found) {
    std::string why;
    for (const auto& f : in.crop.flags) why += " " + f;
    throw ProcessingError("no fluoroscopic region found (" + (why.empty() ? std::string(" no reason") : why) + " )");
  }
  const cv::Mat grey = croppedFluoro(monitor, in.crop);
  for (const auto& f : in.crop.flags) in.flags.push_back("crop:" + f);
  timer.mark(in.timing, "crop");

  in.carm = carm;
  if (reader && layout) {
    in.reading = reader->read(monitor, *layout);
    for (const FieldReading& f : in.reading.fields)
      if (f.kind == MonitorFieldKind::Sid && f.valid) in.sidRead = true;
    in.flags.insert(in.flags.end(), in.reading.flags.begin(), in.reading.flags.end());
    if (in.reading.sidMm) in.carm.sid = *in.reading.sidMm;
    else in.notes.push_back("no SID read: the configured " + std::to_string(carm.sid) + " mm kept");
  }
  timer.mark(in.timing, "ocr");

  if (in.carm.width != grey.cols || in.carm.height != grey.rows) {
    in.notes.push_back("the C-arm's image_size " + std::to_string(in.carm.width) + "x" +
                       std::to_string(in.carm.height) + " replaced by the crop's " + std::to_string(grey.cols) + "x" +
                       std::to_string(grey.rows));
    in.carm.width = grey.cols;
    in.carm.height = grey.rows;
    in.carm.principalPoint.reset();
  }
  in.lineIntegral = monitorLineIntegral(grey, intensity);
  if (cv::countNonZero(in.crop.mask) < int(in.crop.mask.total())) {
    std::vector<float> inside;
    inside.reserve(in.crop.mask.total());
    for (int y = 0; y < in.lineIntegral.rows; ++y) {
      const uchar* m = in.crop.mask.ptr<uchar>(y);
      const float* l = in.lineIntegral.ptr<float>(y);
      for (int x = 0; x < in.lineIntegral.cols; ++x)
        if (m[x]) inside.push_back(l[x]);
    }
    if (!inside.empty()) {
      std::nth_element(inside.begin(), inside.begin() + inside.size() / 2, inside.end());
      in.lineIntegral.setTo(inside[inside.size() / 2], in.crop.mask == 0);
    }
  }
  timer.mark(in.timing, "line integral");
  return in;
}

bool ConditionedFrame::flagged() const {
  return !input.reading.geometryValid() || hasFlag(decomposition.flags, "fiducial_inpainted") ||
         hasFlag(decomposition.flags, "no_fiducials");
}

ConditionedFrame conditionMonitorFrame(const cv::Mat& monitor, const MonitorLayout& layout, const CArmSpec& carm,
                                       const FrameDefinition& frame, OverlayReader& reader,
                                       const ConditioningOptions& options) {
  ConditionedFrame out;
  out.input = readMonitorInput(monitor, &layout, carm, monitorIntensityFor(carm), &reader);
  MonitorInput& in = out.input;
  out.timing = in.timing;
  out.notes = in.notes;
  StepTimer timer;

  // The pose on the raw crop: it seeds the decomposition (every fiducial in view, where the
  // detector would find only what stands out) and checks the angles read.
  const CArmCamera cam = in.carm.camera();
  CArmPoseOptions po;
  po.threads = options.threads;
  try {
    out.pose = estimateCArmPose(in.lineIntegral, cam, frame, po);
  } catch (const ProcessingError& e) { out.notes.push_back(std::string("no C-arm pose on the raw crop: ") + e.what()); }
  // The angles read are kept only where the pose agrees (a glyph misread alike in every
  // rendering is caught here); without a pose they stay unchecked.
  if (out.pose) {
    const ReadingCrossCheck cc = crossCheckAngles(in.reading, out.pose->FGToSource);
    for (const AngleCrossCheck* a : {&cc.primary, &cc.secondary})
      if (a->disagrees)
        out.notes.push_back(std::string(a == &cc.primary ? "primary" : "secondary") + " angle read " +
                            std::to_string(*a->readDeg) + " deg, the C-arm pose implies " + std::to_string(a->poseDeg) +
                            " deg: the reading is refused");
  } else if (in.reading.primaryDeg || in.reading.secondaryDeg) {
    out.notes.push_back("the angles read are not checked against a pose (no C-arm pose)");
  }
  if (in.reading.primaryDeg && in.reading.secondaryDeg)
    in.carm.angles = CArmSpec::Angles{*in.reading.primaryDeg, *in.reading.secondaryDeg};
  // The flags after the cross-check (it adds "<field>:disagrees_with_pose").
  for (const auto& f : in.crop.flags) out.flags.push_back("crop:" + f);
  out.flags.insert(out.flags.end(), in.reading.flags.begin(), in.reading.flags.end());
  timer.mark(out.timing, "pose");

  DecompositionOptions dopt =
      decompositionOptionsFor(cam, frame, out.pose ? std::optional<Mat4>(out.pose->FGToSource) : std::nullopt);
  dopt.threads = options.threads;
  dopt.detection.threads = options.threads;
  if (out.pose) {
    // A pose's projections are good to half a pixel and its sizes to 2%.
    dopt.centrePriorPx = 0.5;
    dopt.radiusPrior = 0.02;
    out.decomposition = decomposeFluoro(in.lineIntegral, predictedFiducials(frame, cam, out.pose->FGToSource),
                                        SeedKind::Predicted, dopt);
  } else {
    out.decomposition = decomposeFluoro(in.lineIntegral, dopt);
  }
  for (const auto& f : out.decomposition.flags) out.flags.push_back("decomposition:" + f);
  timer.mark(out.timing, "decomposition");

  out.fiducials = detectFiducials(in.lineIntegral, dopt.detection, out.decomposition.residual);
  timer.mark(out.timing, "detect on residual");
  return out;
}

} // namespace mtfn

#include "Pose/CArmPoseEstimator.h"

#include "Core/Error.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace mtfn {
namespace {

constexpr std::string_view poseStage = "pose";

/// The blob diameter range (px) the frame's fiducials can have: from the prior's depths with
/// a margin for its error, else from the depth range.
std::pair<double, double> expectedDiameters(const CArmCamera& cam, const FrameDefinition& frame,
                                            const CArmPoseOptions& o) {
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  double dMin = 1e300, dMax = 0;
  for (const Fiducial& fid : frame.fiducials) {
    if (o.priorFGToSource) {
      // Sizes from the prior's depths, with a margin for its error.
      const double z = transformPoint(*o.priorFGToSource, fid.center).z();
      if (z <= 0) continue;
      dMin = std::min(dMin, 0.8 * fid.diameter * f / z);
      dMax = std::max(dMax, 1.25 * fid.diameter * f / z);
    } else {
      dMin = std::min(dMin, fid.diameter * f / o.maxDepth);
      dMax = std::max(dMax, fid.diameter * f / o.minDepth);
    }
  }
  if (!(dMax > 0)) throw ProcessingError("C-arm pose: the prior puts the frame behind the source");
  return {dMin, dMax};
}

/// With a prior (the previous frame's pose in live navigation) only the neighbourhood of
/// its predicted pattern is searched: the box around the predicted centres widened by
/// o.priorSearchDiameters of the largest expected blob (the matcher's registration
/// absorbs a prior that far off). The whole image without a prior, or when the prior
/// sees the frame outside the image.
cv::Rect priorSearchBox(const CArmCamera& cam, const FrameDefinition& frame, const CArmPoseOptions& o, double dMax,
                        const cv::Rect& full) {
  cv::Rect roi = full;
  if (o.priorFGToSource && o.priorSearchDiameters > 0) {
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    for (const Fiducial& fid : frame.fiducials) {
      const Vec3 p = transformPoint(*o.priorFGToSource, fid.center);
      if (p.z() <= 0) continue;
      const Vec2 uv = cam.project(p);
      u0 = std::min(u0, uv.x()), u1 = std::max(u1, uv.x()), v0 = std::min(v0, uv.y()), v1 = std::max(v1, uv.y());
    }
    const double m = o.priorSearchDiameters * dMax;
    if (u1 >= u0) {
      const int x0 = int(std::floor(u0 - m)), y0 = int(std::floor(v0 - m));
      roi = cv::Rect(x0, y0, int(std::ceil(u1 + m)) - x0 + 1, int(std::ceil(v1 + m)) - y0 + 1) & full;
      if (roi.width < 4 * dMax || roi.height < 4 * dMax) roi = full; // the prior sees the frame outside the image
    }
  }
  return roi;
}

/// Detection inside `roi` (the whole image or the prior's box), in full-image pixels.
std::vector<FiducialDetection> detectIn(const cv::Mat& L, const cv::Mat& residual, const FiducialDetectionOptions& det,
                                        const cv::Rect& roi) {
  const cv::Rect full(0, 0, L.cols, L.rows);
  std::vector<FiducialDetection> d = roi == full
                                         ? detectFiducials(L, det, residual)
                                         : detectFiducials(L(roi), det, residual.empty() ? residual : residual(roi));
  for (auto& e : d) e.uv += Vec2(roi.x, roi.y);
  return d;
}

/// Whether the search box missed part of the pattern: the pose found puts a fiducial's blob
/// that is inside the image outside the box (or it found too few).
bool boxMissesPattern(const FiducialMatch& m, const CArmCamera& cam, const FrameDefinition& frame, const cv::Mat& L,
                      const cv::Rect& roi, double dMax) {
  if (m.size() < std::min<size_t>(6, frame.fiducials.size())) return true;
  const double r = 0.5 * dMax;
  for (const Fiducial& fid : frame.fiducials) {
    const Vec3 p = transformPoint(m.FGToSource, fid.center);
    if (p.z() <= 0) continue;
    const Vec2 uv = cam.project(p);
    const bool inImage = uv.x() >= r && uv.y() >= r && uv.x() <= L.cols - 1 - r && uv.y() <= L.rows - 1 - r;
    const bool inBox = uv.x() >= roi.x + r && uv.y() >= roi.y + r && uv.x() <= roi.x + roi.width - 1 - r &&
                       uv.y() <= roi.y + roi.height - 1 - r;
    if (inImage && !inBox) return true;
  }
  return false;
}

/// A weak match may be a mirrored image: if the detections flipped in u are explained
/// clearly better, stop and say so rather than return a pose of the mirror image.
/// With a prior that the match agrees with, the previous frame was not mirrored either.
std::string mirroredReason(const std::vector<FiducialDetection>& detections, const FiducialMatch& m,
                           const CArmCamera& cam, const FrameDefinition& frame, const CArmPoseOptions& o,
                           const FiducialMatchOptions& matching) {
  const bool priorAgrees = o.priorFGToSource && m.size() >= 6 && m.rmsPx < 1.5;
  // "Weak": fewer than 12 pairs or more than 1.5 px RMS (raw-image detections with anatomy
  // scatter by about a pixel; a good match is not weak).
  if (!(o.matching.searchMirrored && !priorAgrees && (m.size() < 12 || m.rmsPx > 1.5))) return {};
  std::vector<FiducialDetection> flipped = detections;
  for (auto& d : flipped) d.uv.x() = cam.width() - 1 - d.uv.x();
  FiducialMatchOptions noMirror = matching;
  noMirror.searchMirrored = false;
  const FiducialMatch f = matchFiducialsWithoutPrior(flipped, frame, cam, noMirror);
  if (f.size() >= 6 && f.size() >= m.size() + 3 && f.rmsPx < std::max(1.0, m.rmsPx))
    return "the fiducial pattern matches far better mirrored (" + std::to_string(f.size()) + " vs " +
           std::to_string(m.size()) + " fiducials): the image looks stored mirrored; set \"flip\" in carm.json";
  return {};
}

/// Detection and matching: with a prior, in its search box first (the whole image when the
/// box misses part of the pattern), prior-free when that matches too few. `roi`: the box.
FiducialMatch detectAndMatch(const cv::Mat& L, const CArmCamera& cam, const FrameDefinition& frame,
                             const CArmPoseOptions& o, const cv::Mat& residual, const FiducialDetectionOptions& det,
                             const cv::Rect& roi, double dMax, CArmPoseEstimate& est, const RunControl& control) {
  const cv::Rect full(0, 0, L.cols, L.rows);
  est.detections = detectIn(L, residual, det, roi);
  control.report({poseStage, 0, std::numeric_limits<double>::quiet_NaN(), 0.6});
  FiducialMatchOptions matching = o.matching;
  if (matching.threads == 0) matching.threads = o.threads;
  FiducialMatch m;
  if (o.priorFGToSource) m = matchFiducials(est.detections, frame, cam, *o.priorFGToSource, matching);
  if (roi != full && boxMissesPattern(m, cam, frame, L, roi, dMax)) {
    est.detections = detectIn(L, residual, det, full);
    m = matchFiducials(est.detections, frame, cam, *o.priorFGToSource, matching);
  }
  auto priorFree = [&](const std::vector<FiducialDetection>& dets, FiducialMatch& best) {
    if (best.size() >= std::min<size_t>(6, frame.fiducials.size())) return;
    FiducialMatchOptions noMirror = matching;
    noMirror.searchMirrored = false;
    const FiducialMatch free = matchFiducialsWithoutPrior(dets, frame, cam, noMirror);
    if (free.size() > best.size() || (free.size() == best.size() && free.rmsPx < best.rmsPx)) best = free;
  };
  priorFree(est.detections, m);
  // Incomplete: fewer than lowFiducialCount pairs, or more than one (and 10 %) of the
  // spheres the pose expects in view missed.
  const auto incomplete = [&](const FiducialMatch& x) {
    if (static_cast<int>(x.size()) < o.lowFiducialCount) return true;
    const FiducialMatchReport r = reportMatch(est.detections, frame, cam, x, matching);
    return int(r.missedIds.size()) > std::max(1, r.expectedInView / 10);
  };
  if (o.traceRetry > 0 && incomplete(m)) {
    // A poor match: the FG's coil traces may hide or bias the spheres. Detect again with
    // the traces removed (the whole image) and keep the better match.
    FiducialDetectionOptions traced = det;
    traced.traceLengthDiameters = o.traceRetry;
    std::vector<FiducialDetection> dets = detectIn(L, residual, traced, full);
    FiducialMatch t;
    if (o.priorFGToSource) t = matchFiducials(dets, frame, cam, *o.priorFGToSource, matching);
    priorFree(dets, t);
    if (t.size() > m.size() || (t.size() == m.size() && t.size() > 0 && t.rmsPx < m.rmsPx)) {
      m = t;
      est.detections = std::move(dets);
      est.tracesRemoved = true;
    }
  }
  const std::string mirrored = mirroredReason(est.detections, m, cam, frame, o, matching);
  if (!mirrored.empty()) {
    est.refusal = mirrored;
    est.mirrored = true;
  }
  est.report = reportMatch(est.detections, frame, cam, m, matching);
  if (est.mirrored) est.report.mirrored = true;
  return m;
}

/// Why the pairs cannot give a pose to trust (empty: they can): the matcher's refusal
/// (fewer than 6 consistent, flat, ambiguous), or too few pairs.
std::string pairsRefusal(const FiducialMatch& m, const FrameDefinition& frame, size_t detections) {
  if (!m.refusal.empty()) return m.refusal;
  if (m.size() < 4)
    return "only " + std::to_string(m.size()) + " of " + std::to_string(frame.fiducials.size()) +
           " fiducials matched (" + std::to_string(detections) + " blobs detected); PnP needs 4";
  // Four or five pairs fit some wrong pose too; below six, only a near-exact fit is
  // believed (Docs/Algorithms.md 3.3: do not navigate on a bad match).
  if (m.size() < 6 && m.rmsPx > 1.0)
    return "only " + std::to_string(m.size()) + " fiducials matched, at " + std::to_string(m.rmsPx) +
           " px RMS: not trustworthy (" + std::to_string(detections) + " blobs detected)";
  return {};
}

/// The DLT of the pairs, its camera, and its SID against the nominal one: dlt_unavailable
/// (too few or coplanar pairs), sid_mismatch, or the note "SID not verified". Throws
/// ProcessingError when the DLT camera is left-handed (a mirrored image).
void checkDltIntrinsics(CArmPoseEstimate& est, const std::vector<Vec3>& X, const CArmCamera& cam,
                        const CArmPoseOptions& o) {
  try {
    est.dlt = estimateProjectionDlt(est.uv, X);
    est.dltCamera = decomposeProjection(est.dlt->P, X.front());
    if (est.dltCamera->mirrored) {
      est.refusal = "the DLT camera is left-handed: the image looks stored mirrored; set \"flip\" in carm.json";
      est.mirrored = true;
      return;
    }
    const Mat3& K = est.dltCamera->K;
    est.dltSid = 0.5 * (K(0, 0) * cam.pixelSpacing().x() + K(1, 1) * cam.pixelSpacing().y());
    // A mismatch is a disagreement beyond the tolerance AND beyond what the detections'
    // scatter explains (3 jackknife sd); measured on raw images at 2000 photons the DLT's SID
    // alone scattered 743-1159 mm about a true 1000 (a third of the views "mismatched"). The
    // jackknife (~0.5 ms) only runs when the tolerance is exceeded.
    const double rel = std::abs(est.dltSid - cam.sid()) / cam.sid();
    if (rel > o.sidTolerance) {
      est.dltSidSd = dltImpliedSid(est.uv, X, cam.pixelSpacing()).sdMm;
      const double relSd = est.dltSidSd / cam.sid();
      const auto pct = [](double x) {
        std::ostringstream p;
        p << std::fixed << std::setprecision(1) << 100 * x << "%";
        return p.str();
      };
      std::ostringstream s;
      s << std::fixed << std::setprecision(0);
      if (rel > o.sidSignificance * relSd) {
        est.flags.push_back("sid_mismatch");
        s << "the DLT's focal length implies SID " << est.dltSid << " +- " << est.dltSidSd << " mm, nominal "
          << cam.sid() << " mm (" << pct(rel) << " apart): check the SID reading";
      } else {
        s << "SID not verified: the DLT's SID " << est.dltSid << " mm is " << pct(rel) << " from the nominal "
          << cam.sid() << " mm, within its uncertainty (";
        if (std::isfinite(relSd))
          s << "+- " << est.dltSidSd << " mm, " << o.sidSignificance << " sd = " << pct(o.sidSignificance * relSd);
        else s << "unknown: too few or too flat fiducials";
        s << ")";
      }
      est.notes.push_back(s.str());
    }
  } catch (const ProcessingError& e) {
    est.dlt.reset();
    est.dltCamera.reset();
    est.flags.push_back("dlt_unavailable");
    est.notes.push_back(e.what());
  }
}

CArmPoseEstimate cancelledEstimate() {
  CArmPoseEstimate est;
  est.cancelled = true;
  return est;
}

/// A refused estimate keeps the detections, the report and the reason; the pose and the
/// pairs are cleared so that nothing downstream can use them.
CArmPoseEstimate refused(CArmPoseEstimate& est, std::string reason) {
  CArmPoseEstimate r;
  r.detections = std::move(est.detections);
  r.report = std::move(est.report);
  r.mirrored = est.mirrored;
  r.tracesRemoved = est.tracesRemoved;
  r.refusal = std::move(reason);
  if (r.report.refusal.empty()) r.report.refusal = r.refusal;
  return r;
}

} // namespace

CArmPoseEstimate tryEstimateCArmPose(const cv::Mat& L, const CArmCamera& cam, const FrameDefinition& frame,
                                     const CArmPoseOptions& o, const cv::Mat& residual, const RunControl& control) {
  if (frame.fiducials.empty()) throw InputError("C-arm pose: the frame definition has no fiducials");
  if (L.cols != cam.width() || L.rows != cam.height())
    throw InputError("C-arm pose: image " + std::to_string(L.cols) + "x" + std::to_string(L.rows) +
                     " does not match the camera's " + std::to_string(cam.width()) + "x" +
                     std::to_string(cam.height()));
  control.report({poseStage, 0, std::numeric_limits<double>::quiet_NaN(), 0});
  if (control.cancelled()) return cancelledEstimate();
  const auto [dMin, dMax] = expectedDiameters(cam, frame, o);

  CArmPoseEstimate est;
  FiducialDetectionOptions det;
  det.minDiameterPx = dMin;
  det.maxDiameterPx = dMax;
  det.thresholdSigma = o.thresholdSigma;
  det.threads = o.threads;
  const cv::Rect roi = priorSearchBox(cam, frame, o, dMax, cv::Rect(0, 0, L.cols, L.rows));
  const FiducialMatch m = detectAndMatch(L, cam, frame, o, residual, det, roi, dMax, est, control);
  if (!est.refusal.empty()) return refused(est, est.refusal);
  if (const std::string why = pairsRefusal(m, frame, est.detections.size()); !why.empty()) return refused(est, why);
  if (control.cancelled()) return cancelledEstimate();
  control.report({poseStage, 0, std::numeric_limits<double>::quiet_NaN(), 0.9});

  std::vector<Vec3> X;
  for (size_t n = 0; n < m.size(); ++n) {
    est.fiducialIds.push_back(frame.fiducials[m.fiducial[n]].id);
    est.uv.push_back(est.detections[m.detection[n]].uv);
    X.push_back(frame.fiducials[m.fiducial[n]].center);
  }
  est.FGToSource = m.FGToSource;
  est.pnpRmsPx = m.rmsPx;
  if (static_cast<int>(m.size()) < o.lowFiducialCount) {
    est.flags.push_back("low_fiducial_count");
    est.notes.push_back(std::to_string(m.size()) + " fiducials matched (fewer than " +
                        std::to_string(o.lowFiducialCount) + ")");
  }
  checkDltIntrinsics(est, X, cam, o);
  if (!est.refusal.empty()) return refused(est, est.refusal);
  control.report({poseStage, 0, est.pnpRmsPx, 1});
  return est;
}

CArmPoseEstimate estimateCArmPose(const cv::Mat& L, const CArmCamera& cam, const FrameDefinition& frame,
                                  const CArmPoseOptions& o, const cv::Mat& residual, const RunControl& control) {
  CArmPoseEstimate est = tryEstimateCArmPose(L, cam, frame, o, residual, control);
  if (!est.refusal.empty())
    throw ProcessingError("C-arm pose refused: " + est.refusal + " [" + est.report.summary() + "]");
  return est;
}

} // namespace mtfn

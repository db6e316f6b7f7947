#include "Decomposition/FluoroDecomposition.h"

#include "Core/Error.h"
#include "Core/Parallel.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

void checkImage(const cv::Mat& L) {
  if (L.empty()) throw InputError("decomposition: the image is empty");
  if (L.type() != CV_32FC1) throw InputError("decomposition: the image must be CV_32F, one channel (line integrals)");
  if (!cv::checkRange(L)) throw InputError("decomposition: the image has non-finite values");
}

/// The window of a sphere model (its reach plus the fit's margin), clipped to the image.
cv::Rect windowOf(const SphereModel& m, double margin, const cv::Size& size) {
  const double r = m.reachPx() + margin + 1;
  const int x0 = std::max(0, int(std::floor(m.centre.x() - r))), y0 = std::max(0, int(std::floor(m.centre.y() - r)));
  const int x1 = std::min(size.width, int(std::ceil(m.centre.x() + r)) + 1);
  const int y1 = std::min(size.height, int(std::ceil(m.centre.y() + r)) + 1);
  return x1 > x0 && y1 > y0 ? cv::Rect(x0, y0, x1 - x0, y1 - y0) : cv::Rect();
}

/// Whether two models' reaches overlap (a neighbour's model reaches into the other's fit window).
bool touches(const SphereModel& a, const SphereModel& b, double margin) {
  return (a.centre - b.centre).norm() < a.reachPx() + b.reachPx() + margin;
}

/// Fit the spheres `which` selects (all when empty) on `image` minus the other spheres'
/// current models, each in its own window copy (so the fits are independent and run in
/// parallel); the others' fits are left as they are.
void fitAll(const cv::Mat& image, std::vector<SphereModel>& models, std::vector<SphereFit>& fits, bool fitSigma,
            const DecompositionOptions& o, int threads, const std::vector<char>& which = {}) {
  SphereFitOptions fo;
  fo.fitSigma = fitSigma;
  fo.centrePriorPx = o.centrePriorPx;
  fo.radiusPrior = o.radiusPrior;
  fits.resize(models.size());
  std::vector<long> toFit; // the models asked for (all when `which` is empty)
  for (size_t i = 0; i < models.size(); ++i)
    if (which.empty() || which[i]) toFit.push_back(long(i));
  parallelFor(long(toFit.size()), threads, [&](long b, long e) {
    for (long j = b; j < e; ++j) {
      const size_t i = size_t(toFit[size_t(j)]);
      const SphereModel& m = models[i];
      const cv::Rect roi = windowOf(m, fo.marginPx, image.size());
      fits[i] = SphereFit{};
      if (roi.empty()) continue;
      // The window less the neighbours' models that reach into it.
      cv::Mat win = image(roi).clone();
      for (size_t k = 0; k < models.size(); ++k) {
        if (k == i || !(models[k].amplitude > 0) || !touches(m, models[k], fo.marginPx + 2)) continue;
        SphereModel other = models[k];
        other.centre -= Vec2(roi.x, roi.y);
        addSphereModel(win, other, -1.0);
      }
      SphereModel local = m;
      local.centre -= Vec2(roi.x, roi.y);
      SphereFit f = fitSphereModel(win, local, fo);
      f.model.centre += Vec2(roi.x, roi.y);
      fits[i] = f;
    }
  });
}

} // namespace

std::vector<FiducialDetection> predictedFiducials(const FrameDefinition& frame, const CArmCamera& cam, const Mat4& T) {
  std::vector<FiducialDetection> out;
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  for (const Fiducial& fid : frame.fiducials) {
    const Vec3 p = transformPoint(T, fid.center);
    if (!(p.z() > fid.diameter)) continue;
    FiducialDetection d;
    d.uv = cam.project(p);
    d.diameterPx = fid.diameter * f / p.z();
    const double r = 0.5 * d.diameterPx;
    if (d.uv.x() < -r || d.uv.y() < -r || d.uv.x() > cam.width() - 1 + r || d.uv.y() > cam.height() - 1 + r) continue;
    out.push_back(d);
  }
  return out;
}

DecompositionOptions decompositionOptionsFor(const CArmCamera& cam, const FrameDefinition& frame,
                                             const std::optional<Mat4>& T, double minDepth, double maxDepth,
                                             double coilWidthMm) {
  if (!(minDepth > 0) || !(maxDepth >= minDepth)) throw InputError("decomposition: need 0 < min depth <= max depth");
  DecompositionOptions o;
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  double dMin = 1e300, dMax = 0, zBottom = 0;
  int nBottom = 0;
  for (const Fiducial& fid : frame.fiducials) {
    if (T) {
      const double z = transformPoint(*T, fid.center).z();
      if (!(z > 0)) continue;
      dMin = std::min(dMin, 0.8 * fid.diameter * f / z);
      dMax = std::max(dMax, 1.25 * fid.diameter * f / z);
      if (fid.layer == Fiducial::Layer::Bottom) zBottom += z, ++nBottom;
    } else {
      dMin = std::min(dMin, fid.diameter * f / maxDepth);
      dMax = std::max(dMax, fid.diameter * f / minDepth);
    }
  }
  if (dMax > 0) {
    o.detection.minDiameterPx = dMin;
    o.detection.maxDiameterPx = dMax;
  }
  // The FG's coils lie just below the bottom layer: its depth, or mid-range.
  const double z = nBottom ? zBottom / nBottom : 0.5 * (minDepth + maxDepth);
  o.coil.traceWidthPx = std::max(1.5, coilWidthMm * f / z);
  // The shortest stretch: a sixth of the image's smaller side, at least 40 px.
  o.coil.minLengthPx = std::max(40.0, std::min(cam.width(), cam.height()) / 6.0);
  return o;
}

FluoroDecomposition decomposeFluoro(const cv::Mat& L, const DecompositionOptions& o) {
  checkImage(L);
  StepTimer timer;
  std::vector<StepTime> detectTime;
  std::vector<FiducialDetection> seeds;
  if (o.fiducials) seeds = detectFiducials(L, o.detection);
  timer.mark(detectTime, "detect");
  FluoroDecomposition d = decomposeFluoro(L, seeds, SeedKind::Detected, o);
  d.timing.insert(d.timing.begin(), detectTime.begin(), detectTime.end());
  return d;
}

FluoroDecomposition decomposeFluoro(const cv::Mat& L, const std::vector<FiducialDetection>& seeds, SeedKind kind,
                                    const DecompositionOptions& o) {
  checkImage(L);
  if (!(o.peakTolerance > 0) || !(o.radiusTolerance > 0)) throw InputError("decomposition: tolerances must be > 0");
  const int threads = o.threads > 0 ? o.threads : defaultThreadCount();
  StepTimer timer;
  FluoroDecomposition out;
  out.fiducialImage = cv::Mat::zeros(L.size(), CV_32F);
  out.coilImage = cv::Mat::zeros(L.size(), CV_32F);
  out.inpainted = cv::Mat::zeros(L.size(), CV_8U);

  // 1. Spheres on the raw image, blur free per sphere unless given.
  std::vector<SphereModel> models;
  std::vector<double> seedR;
  if (o.fiducials)
    for (const FiducialDetection& s : seeds) {
      if (!(s.diameterPx > 1) || !s.uv.allFinite()) continue;
      SphereModel m;
      m.centre = s.uv;
      m.radiusPx = 0.5 * s.diameterPx;
      m.sigmaPx = o.blurSigmaPx >= 0 ? o.blurSigmaPx : 0.7;
      models.push_back(m);
      seedR.push_back(m.radiusPx);
    }
  std::vector<SphereFit> fits;
  std::vector<char> good(models.size(), 0);
  // Which fits agree with the others: converged, radius near the seed's, peak near the median's.
  auto judge = [&]() {
    std::vector<double> peaks;
    for (size_t i = 0; i < fits.size(); ++i)
      if (fits[i].converged) peaks.push_back(fits[i].model.peak());
    const double ref = median(peaks);
    for (size_t i = 0; i < fits.size(); ++i) {
      const SphereFit& f = fits[i];
      good[i] = f.converged && std::abs(f.model.radiusPx / seedR[i] - 1) <= o.radiusTolerance &&
                (peaks.size() < 3 || std::abs(f.model.peak() / ref - 1) <= o.peakTolerance);
    }
  };
  // The models the next steps subtract: the good fits (bad ones keep contributing nothing).
  auto current = [&]() {
    std::vector<SphereModel> cur;
    for (size_t i = 0; i < models.size(); ++i) {
      SphereModel m = good[i] ? fits[i].model : models[i];
      if (!good[i]) m.amplitude = 0;
      cur.push_back(m);
    }
    return cur;
  };
  if (!models.empty()) {
    // Two sweeps: the first without neighbours, the second with their first models removed
    // (only for the spheres a good neighbour's model reaches into: the others' windows are
    // what they were).
    fitAll(L, models, fits, o.blurSigmaPx < 0, o, threads);
    judge();
    std::vector<SphereModel> cur = current();
    std::vector<char> crowded(models.size(), 0);
    for (size_t i = 0; i < models.size(); ++i)
      for (size_t k = 0; k < models.size(); ++k)
        if (k != i && good[k] && touches(cur[i], cur[k], SphereFitOptions().marginPx + 2)) crowded[i] = 1;
    if (std::any_of(crowded.begin(), crowded.end(), [](char c) { return c != 0; })) {
      fitAll(L, cur, fits, o.blurSigmaPx < 0, o, threads, crowded);
      judge();
    }
  }
  // The blur: the median of the good fits' (one focal spot, one detector).
  out.blurSigmaPx = o.blurSigmaPx;
  if (o.blurSigmaPx < 0) {
    std::vector<double> s;
    for (size_t i = 0; i < fits.size(); ++i)
      if (good[i]) s.push_back(fits[i].model.sigmaPx);
    out.blurSigmaPx = s.empty() ? 0.7 : median(s);
  }
  timer.mark(out.timing, "spheres");

  // 2. Coil traces on the image without the spheres; the discs of spheres that did not fit
  // stay out of the traces' profiles.
  cv::Mat ignore = cv::Mat::zeros(L.size(), CV_8U);
  {
    cv::Mat spheres = cv::Mat::zeros(L.size(), CV_32F);
    for (const SphereModel& m : current()) addSphereModel(spheres, m);
    for (size_t i = 0; i < models.size(); ++i)
      if (!good[i])
        cv::circle(ignore, cv::Point(int(std::lround(models[i].centre.x())), int(std::lround(models[i].centre.y()))),
                   int(std::ceil(models[i].radiusPx + 3)), cv::Scalar(255), cv::FILLED);
    if (o.coils) {
      CoilTraceOptions co = o.coil;
      co.threads = threads;
      CoilEstimate ce = estimateCoilTraces(L - spheres, co, ignore);
      out.coilImage = ce.image;
      out.coilTraces = std::move(ce.traces);
      if (out.coilTraces.empty()) out.flags.push_back("no_coil_traces");
    }
  }
  timer.mark(out.timing, "coils");

  // 3. Spheres the first detection missed (a trace across one hides it), then all of them
  // again on the image without the traces, the blur fixed.
  const size_t seeded = models.size();
  if (o.redetect && o.fiducials && o.coils && kind == SeedKind::Detected && !out.coilTraces.empty()) {
    const std::vector<FiducialDetection> more = detectFiducials(L - out.coilImage, o.detection);
    for (const FiducialDetection& s : more) {
      if (!(s.diameterPx > 1)) continue;
      bool known = false;
      for (const SphereModel& m : models)
        if ((m.centre - s.uv).norm() < 0.5 * (m.radiusPx + 0.5 * s.diameterPx)) known = true;
      if (known) continue;
      SphereModel m;
      m.centre = s.uv;
      m.radiusPx = 0.5 * s.diameterPx;
      m.sigmaPx = out.blurSigmaPx;
      models.push_back(m);
      seedR.push_back(m.radiusPx);
      good.push_back(0);
      fits.push_back(SphereFit{});
    }
  }
  timer.mark(out.timing, "redetect");
  // (Nothing changed for the fits when no trace was found and no sphere added.)
  if (!models.empty() && (!out.coilTraces.empty() || models.size() > seeded || o.blurSigmaPx < 0)) {
    std::vector<SphereModel> cur = current();
    for (SphereModel& m : cur) m.sigmaPx = out.blurSigmaPx;
    // Refitted: the spheres a trace crosses, the new ones, all when the blur was fitted (it
    // is fixed now); the others' windows hold what they held.
    std::vector<char> redo(models.size(), o.blurSigmaPx < 0 ? 1 : 0);
    for (size_t i = 0; i < models.size(); ++i) {
      if (i >= seeded) redo[i] = 1;
      const cv::Rect roi = windowOf(cur[i], SphereFitOptions().marginPx, L.size());
      if (!roi.empty() && cv::countNonZero(out.coilImage(roi)) > 0) redo[i] = 1;
    }
    const cv::Mat noCoils = L - out.coilImage;
    fitAll(noCoils, cur, fits, false, o, threads, redo);
    judge();
  }
  timer.mark(out.timing, "refit");

  // 4. Keep, inpaint or drop each sphere; subtract the models; inpaint the rest.
  for (size_t i = 0; i < models.size(); ++i) {
    DecomposedFiducial d;
    d.seed = kind;
    if (good[i]) {
      d.model = fits[i].model;
      d.modelled = true;
      d.rmsInside = fits[i].rmsInside;
      addSphereModel(out.fiducialImage, d.model);
    } else if (kind == SeedKind::Predicted) {
      d.model = models[i];
      d.model.sigmaPx = out.blurSigmaPx;
      cv::circle(out.inpainted, cv::Point(int(std::lround(d.model.centre.x())), int(std::lround(d.model.centre.y()))),
                 int(std::ceil(d.model.radiusPx + 2 * out.blurSigmaPx + 1)), cv::Scalar(255), cv::FILLED);
    } else {
      ++out.seedsDropped;
      continue;
    }
    out.fiducials.push_back(d);
  }
  out.artifactFree = L - out.fiducialImage - out.coilImage;
  if (cv::countNonZero(out.inpainted) > 0) {
    // Telea's fast marching on each masked region's neighbourhood only (the whole image
    // would cost its full size for a few discs).
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(out.inpainted.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    const int pad = int(std::ceil(o.inpaintRadiusPx)) + 2;
    for (const auto& c : contours) {
      cv::Rect r = cv::boundingRect(c);
      r.x -= pad, r.y -= pad, r.width += 2 * pad, r.height += 2 * pad;
      r &= cv::Rect(0, 0, L.cols, L.rows);
      cv::Mat patch;
      cv::inpaint(out.artifactFree(r), out.inpainted(r), patch, o.inpaintRadiusPx, cv::INPAINT_TELEA);
      patch.copyTo(out.artifactFree(r), out.inpainted(r));
    }
    out.flags.push_back("fiducial_inpainted");
  }
  if (o.fiducials && out.fiducials.empty()) out.flags.push_back("no_fiducials");
  out.residual = L - out.artifactFree;
  timer.mark(out.timing, "compose");
  return out;
}

} // namespace mtfn

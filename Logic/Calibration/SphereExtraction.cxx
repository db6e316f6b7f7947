#include "Calibration/SphereExtraction.h"

#include "Core/Error.h"
#include "Core/Format.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace mtfn {

namespace {

struct Histogram {
  double lo = 0, width = 1;
  std::vector<double> count; // smoothed
  double centre(int b) const { return lo + (b + 0.5) * width; }
  int bin(double v) const {
    return std::clamp(static_cast<int>((v - lo) / width), 0, static_cast<int>(count.size()) - 1);
  }
};

/// 5 HU bins (wider when the range would need more than 20000 bins), smoothed with the
/// binomial kernel [1 4 6 4 1]/16 so that a noise-free material (a phantom) still has a
/// single-bin maximum at its value and a noisy one loses its bin-to-bin jitter.
Histogram histogram(const VolumeF& ct) {
  float vmin = std::numeric_limits<float>::infinity(), vmax = -vmin;
  for (float v : ct.voxels)
    if (std::isfinite(v)) {
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
  Histogram h;
  if (!(vmax >= vmin)) return h;
  h.width = std::max(5.0, (static_cast<double>(vmax) - vmin) / 20000.0);
  h.lo = vmin - 2.5 * h.width; // room for the smoothing kernel at both ends
  const int bins = static_cast<int>((vmax - h.lo) / h.width) + 4;
  std::vector<double> raw(bins, 0.0);
  for (float v : ct.voxels)
    if (std::isfinite(v)) raw[std::min(bins - 1, static_cast<int>((v - h.lo) / h.width))] += 1;
  h.count.assign(bins, 0.0);
  const double k[5] = {1, 4, 6, 4, 1};
  for (int b = 0; b < bins; ++b)
    for (int d = -2; d <= 2; ++d)
      if (b + d >= 0 && b + d < bins) h.count[b] += k[d + 2] / 16.0 * raw[b + d];
  return h;
}

/// Local maximum over +-3 bins; ties go to the lowest bin so a flat top has one maximum.
bool isPeak(const Histogram& h, int b) {
  if (h.count[b] <= 0) return false;
  for (int d = 1; d <= 3; ++d) {
    if (b - d >= 0 && h.count[b - d] >= h.count[b]) return false;
    if (b + d < static_cast<int>(h.count.size()) && h.count[b + d] > h.count[b]) return false;
  }
  return true;
}

/// Numbers in messages, 1 decimals unless asked otherwise.
std::string fmt(double x, int decimals = 1) { return formatFixed(x, decimals); }

} // namespace

SphereExtractionOptions sphereOptionsFor(double nominalHU, double diameterMm) {
  SphereExtractionOptions o;
  o.expectedLowHU = 0.6 * nominalHU;
  o.expectedHighHU = 1.6 * nominalHU;
  o.nominalDiameterMm = diameterMm;
  return o;
}

std::string SphereExtractionResult::summary() const {
  std::ostringstream s;
  s << spheres.size() << " spheres; threshold " << fmt(thresholdHU) << " HU (target level " << fmt(targetLevelHU)
    << ", background level " << fmt(backgroundLevelHU) << "); " << components
    << " components, rejected: " << rejectedVolume << " by volume, " << rejectedPeak << " by peak HU, " << rejectedShape
    << " by shape, " << rejectedBorder << " at the border";
  return s.str();
}

SphereExtractionResult extractSpheres(const VolumeF& ct, const SphereExtractionOptions& o) {
  const std::string problem = volumeProblem(ct);
  if (!problem.empty()) throw InputError("sphere extraction: unusable CT: " + problem);
  if (!std::isfinite(o.expectedLowHU) || !std::isfinite(o.expectedHighHU) || o.expectedHighHU <= o.expectedLowHU)
    throw InputError("sphere extraction: the expected HU window [" + fmt(o.expectedLowHU) + ", " +
                     fmt(o.expectedHighHU) + "] is empty or not finite");
  if (!(o.nominalDiameterMm > 0) || !std::isfinite(o.nominalDiameterMm))
    throw InputError("sphere extraction: the nominal sphere diameter must be > 0 mm");
  if (!(o.volumeTolerance > 0 && o.volumeTolerance < 1))
    throw InputError("sphere extraction: the volume tolerance must be in (0, 1)");

  SphereExtractionResult res;
  const Histogram h = histogram(ct);
  if (h.count.empty()) throw InputError("sphere extraction: the CT has no finite voxel");
  int target = -1;
  for (int b = 0; b < static_cast<int>(h.count.size()); ++b) {
    const double c = h.centre(b);
    if (c < o.expectedLowHU || c > o.expectedHighHU) continue;
    if (target < 0 || h.count[b] > h.count[target]) target = b;
  }
  if (target < 0 || h.count[target] <= 0)
    throw ProcessingError("sphere extraction: no voxel in the expected HU window [" + fmt(o.expectedLowHU) + ", " +
                          fmt(o.expectedHighHU) + "] of the sphere material (wrong window or wrong CT?)");
  res.targetLevelHU = h.centre(target);
  res.backgroundLevelHU = h.centre(0);
  for (int b = h.bin(o.expectedLowHU) - 1; b >= 0; --b)
    if (h.centre(b) < o.expectedLowHU && isPeak(h, b) && h.count[b] >= h.count[target]) {
      res.backgroundLevelHU = h.centre(b);
      break;
    }
  res.thresholdHU = o.thresholdHU ? *o.thresholdHU : 0.5 * (res.targetLevelHU + res.backgroundLevelHU);
  if (!std::isfinite(res.thresholdHU) || res.thresholdHU >= o.expectedHighHU)
    throw InputError("sphere extraction: threshold " + fmt(res.thresholdHU) + " HU is not below the window's top " +
                     fmt(o.expectedHighHU) + " HU");
  const float t = static_cast<float>(res.thresholdHU);

  const int nx = ct.size[0], ny = ct.size[1], nz = ct.size[2];
  const double voxelVolume = ct.spacing.prod();
  const double r = o.nominalDiameterMm / 2;
  const double nominalVolume = 4.0 / 3.0 * M_PI * r * r * r;
  const double extentLimit = 1.25 * r + ct.spacing.norm();
  // Above-threshold voxels not yet visited; cleared as the flood fill reaches them.
  std::vector<std::uint8_t> open(ct.voxelCount());
  for (size_t n = 0; n < open.size(); ++n) open[n] = ct.voxels[n] > t; // NaN compares false
  std::vector<size_t> stack, members;
  for (int k0 = 0; k0 < nz; ++k0)
    for (int j0 = 0; j0 < ny; ++j0)
      for (int i0 = 0; i0 < nx; ++i0) {
        const size_t seed = ct.offset(i0, j0, k0);
        if (!open[seed]) continue;
        open[seed] = 0;
        stack.assign(1, seed);
        members.clear();
        bool border = false;
        double sw = 0, peak = -std::numeric_limits<double>::infinity();
        Vec3 swi = Vec3::Zero();
        while (!stack.empty()) {
          const size_t n = stack.back();
          stack.pop_back();
          members.push_back(n);
          const int i = static_cast<int>(n % nx), j = static_cast<int>((n / nx) % ny),
                    k = static_cast<int>(n / (static_cast<size_t>(nx) * ny));
          const double v = ct.voxels[n];
          const double w = v - res.thresholdHU;
          sw += w;
          swi += w * Vec3(i, j, k);
          peak = std::max(peak, v);
          if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) border = true;
          auto visit = [&](int a, int b, int c) {
            const size_t m = ct.offset(a, b, c);
            if (open[m]) {
              open[m] = 0;
              stack.push_back(m);
            }
          };
          if (i > 0) visit(i - 1, j, k);
          if (i < nx - 1) visit(i + 1, j, k);
          if (j > 0) visit(i, j - 1, k);
          if (j < ny - 1) visit(i, j + 1, k);
          if (k > 0) visit(i, j, k - 1);
          if (k < nz - 1) visit(i, j, k + 1);
        }
        ++res.components;
        const double volume = members.size() * voxelVolume;
        if (std::abs(volume / nominalVolume - 1) > o.volumeTolerance) {
          ++res.rejectedVolume;
          continue;
        }
        if (peak < o.expectedLowHU || peak > o.expectedHighHU) {
          ++res.rejectedPeak;
          continue;
        }
        if (border) {
          ++res.rejectedBorder;
          continue;
        }
        const Vec3 centroidIndex = swi / sw;
        const Vec3 centre = ct.physicalPoint(centroidIndex);
        double extent = 0;
        for (size_t n : members) {
          const Vec3 idx(static_cast<double>(n % nx), static_cast<double>((n / nx) % ny),
                         static_cast<double>(n / (static_cast<size_t>(nx) * ny)));
          extent = std::max(extent, (ct.physicalPoint(idx) - centre).norm());
        }
        if (extent > extentLimit) {
          ++res.rejectedShape;
          continue;
        }
        res.spheres.push_back({centre, volume, peak, static_cast<int>(members.size())});
      }
  return res;
}

std::vector<DefinitionSphere> frameSpheres(const FrameDefinition& frame) {
  std::vector<DefinitionSphere> s;
  for (const Fiducial& f : frame.fiducials) s.push_back({f.id, f.center, f.diameter});
  return s;
}

std::vector<DefinitionSphere> pyramidSpheres(const PyramidDefinition& pyramid) {
  std::vector<DefinitionSphere> s;
  for (const auto& p : pyramid.spheres) s.push_back({p.id, p.center, p.diameter});
  return s;
}

SphereIdentification identifySpheres(const VolumeF& ct, const std::vector<DefinitionSphere>& definition,
                                     const SphereExtractionOptions& extraction, const PointMatchOptions& match) {
  SphereIdentification id;
  id.extraction = extractSpheres(ct, extraction);
  std::vector<Vec3> measured, def;
  for (const auto& s : id.extraction.spheres) measured.push_back(s.centerMm);
  for (const auto& d : definition) def.push_back(d.center);
  PointMatchOptions mo = match;
  if (mo.labels.empty())
    for (const auto& d : definition) mo.labels.push_back(d.id);
  PointMatchResult m;
  try {
    m = matchPointSets(measured, def, mo);
  } catch (const ProcessingError& e) {
    throw ProcessingError(std::string(e.what()) + " [extraction: " + id.extraction.summary() + "]");
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " [extraction: " + id.extraction.summary() + "]");
  }
  id.definitionToCT = m.definitionToMeasured;
  id.rmsMm = m.rmsMm;
  id.ids.assign(measured.size(), -1);
  for (size_t k = 0; k < measured.size(); ++k)
    if (m.definitionOfMeasured[k] >= 0) id.ids[k] = definition[m.definitionOfMeasured[k]].id;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  id.centroidOfDefinition.assign(definition.size(), Vec3::Constant(nan));
  id.residualsMm = m.residualsMm;
  for (size_t d = 0; d < definition.size(); ++d) {
    if (m.measuredOfDefinition[d] >= 0) id.centroidOfDefinition[d] = measured[m.measuredOfDefinition[d]];
    else id.missingIds.push_back(definition[d].id);
  }
  return id;
}

} // namespace mtfn

#include "Simulation/FrameProjector.h"

#include "Core/Error.h"
#include "DRR/DrrGeometry.h"

#include <algorithm>
#include <cmath>

namespace mtfn {

double sphereChord(const Vec3& o, const Vec3& d, const Vec3& c, double r) {
  // |o + t d - c|^2 = r^2  ->  a t^2 + 2 b t + q = 0
  const double a = d.squaredNorm();
  const Vec3 oc = o - c;
  const double b = oc.dot(d), q = oc.squaredNorm() - r * r;
  const double disc = b * b - a * q;
  if (disc <= 0 || a <= 0) return 0.0;
  const double s = std::sqrt(disc);
  const double t0 = std::max(0.0, (-b - s) / a), t1 = std::min(1.0, (-b + s) / a);
  return t1 > t0 ? (t1 - t0) * std::sqrt(a) : 0.0;
}

namespace {

/// Chord (mm) through an axis-aligned box in FG, of the segment o + t d, t in [0,1].
double boxChord(const Vec3& o, const Vec3& d, const Vec3& lo, const Vec3& hi) {
  double t0 = 0, t1 = 1;
  if (!clipToBox(o, d, lo, hi, t0, t1)) return 0.0;
  return (t1 - t0) * d.norm();
}

/// Distance (mm) in the plane from point p to the nearest coil trace: square loops of
/// the given half-sizes centred at c (the same layout the phantom generator paints).
double distanceToCoils(const Vec2& p, const Vec2& c, const std::vector<double>& halves) {
  double best = 1e300;
  for (double h : halves) {
    const Vec2 q = (p - c).cwiseAbs();
    // Distance to the boundary of the square [-h, h]^2.
    const double dx = q.x() - h, dy = q.y() - h;
    double d;
    if (dx <= 0 && dy <= 0) d = std::min(-dx, -dy);
    else d = std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
    best = std::min(best, d);
  }
  return best;
}

} // namespace

cv::Mat frameLineIntegral(const FrameDefinition& frame, const CArmCamera& cam, const Mat4& FGToSource,
                          const FrameMaterials& m) {
  const std::string problem = rigidTransformProblem(FGToSource);
  if (!problem.empty()) throw InputError("frame projector: FGToSource is not rigid: " + problem);
  cv::Mat L(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
  const Mat4 sourceToFG = invertRigid(FGToSource);
  const Mat3 R = sourceToFG.topLeftCorner<3, 3>();
  const Vec3 focalFG = sourceToFG.topRightCorner<3, 1>();
  auto rayFG = [&](double u, double v) { return Vec3(R * cam.detectorPoint(u, v)); }; // focal spot -> pixel

  // Plates and coils: smooth or thin features, one ray per pixel.
  struct PlateRay {
    double mu;
    Vec3 lo, hi;
    std::vector<double> coilHalves; // empty unless an FG slab with coils drawn
    const FrameDefinition::Plate* plate;
  };
  std::vector<PlateRay> plates;
  for (const auto& p : frame.plates)
    plates.push_back({m.plates ? std::max(0.0, m.muWater * (1.0 + p.hu / 1000.0)) : 0.0, p.center - p.size / 2,
                      p.center + p.size / 2,
                      (m.coils && p.material == "fg") ? coilLoopHalfSizes(p) : std::vector<double>{}, &p});
  for (int v = 0; v < cam.height(); ++v) {
    float* row = L.ptr<float>(v);
    for (int u = 0; u < cam.width(); ++u) {
      const Vec3 d = rayFG(u, v);
      double sum = 0;
      for (const PlateRay& p : plates) {
        if (p.mu > 0) sum += p.mu * boxChord(focalFG, d, p.lo, p.hi);
        if (p.coilHalves.empty() || std::abs(d.z()) < 1e-12) continue;
        // Where the ray crosses the slab's mid-plane, a trace within coilRadius adds the
        // chord of a cylinder lying in the plane, lengthened by the ray's obliquity.
        const Vec3& c = p.plate->center;
        const double t = (c.z() - focalFG.z()) / d.z();
        if (t <= 0 || t >= 1) continue;
        const Vec3 x = focalFG + t * d;
        if (x.x() < p.lo.x() || x.x() > p.hi.x() || x.y() < p.lo.y() || x.y() > p.hi.y()) continue;
        const double dist = distanceToCoils(x.head<2>(), c.head<2>(), p.coilHalves);
        if (dist >= m.coilRadius) continue;
        const double cosTheta = std::abs(d.normalized().z());
        sum += m.muCoil * 2 * std::sqrt(m.coilRadius * m.coilRadius - dist * dist) / std::max(cosTheta, 0.2);
      }
      row[u] = static_cast<float>(sum);
    }
  }

  // Spheres: exact chords, averaged over s x s sub-rays per pixel so the blob's
  // intensity-weighted centroid is not biased by the pixel grid.
  if (m.fiducials) {
    const int s = std::max(1, m.sphereSupersampling);
    for (const Fiducial& f : frame.fiducials) {
      const Vec3 cS = transformPoint(FGToSource, f.center);
      if (cS.z() <= f.diameter) continue;
      const double r = f.diameter / 2;
      // Conservative pixel box: the sphere's angular radius at its depth, plus margin.
      const Vec2 uv = cam.project(cS);
      const double reach =
          (r / std::sqrt(std::max(1e-9, cS.z() * cS.z() - r * r))) * cam.sid() / cam.pixelSpacing().minCoeff() * 1.5 +
          2;
      const int u0 = std::max(0, int(std::floor(uv.x() - reach))),
                u1 = std::min(cam.width() - 1, int(std::ceil(uv.x() + reach)));
      const int v0 = std::max(0, int(std::floor(uv.y() - reach))),
                v1 = std::min(cam.height() - 1, int(std::ceil(uv.y() + reach)));
      const Vec3 cFG = f.center;
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          double acc = 0;
          for (int b = 0; b < s; ++b)
            for (int a = 0; a < s; ++a) {
              const double du = (a + 0.5) / s - 0.5, dv = (b + 0.5) / s - 0.5;
              acc += sphereChord(focalFG, rayFG(u + du, v + dv), cFG, r);
            }
          L.at<float>(v, u) += static_cast<float>(m.muAluminium * acc / (s * s));
        }
    }
  }
  return L;
}

} // namespace mtfn

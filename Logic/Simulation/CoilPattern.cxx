#include "Simulation/CoilPattern.h"

#include "Core/Error.h"

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

/// Distance to the boundary of the rectangle [-a, a] x [-b, b].
double toRectangle(const Vec2& q, double a, double b) {
  const double dx = std::abs(q.x()) - a, dy = std::abs(q.y()) - b;
  if (dx <= 0 && dy <= 0) return std::min(-dx, -dy);
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
}

} // namespace

namespace {

/// FG (x, y) in the pattern's axes (about its centre, rotated by -rotationDeg); false
/// outside its extent.
bool patternAxes(const CoilPattern& p, const Vec2& xy, Vec2& q) {
  const double c = std::cos(p.rotationDeg * M_PI / 180), s = std::sin(p.rotationDeg * M_PI / 180);
  const Vec2 d = xy - p.centre;
  q = Vec2(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  return std::abs(q.x()) <= p.halfExtent + p.traceWidthMm && std::abs(q.y()) <= p.halfExtent + p.traceWidthMm;
}

/// A grid's distance to the nearest line of each family (lines at multiples of the pitch,
/// offset by half a pitch from the centre).
Vec2 gridDistances(const CoilPattern& p, const Vec2& q) {
  auto toLines = [&](double x) { return std::abs(x - p.pitch * (std::floor(x / p.pitch) + 0.5)); };
  return Vec2(toLines(q.x()), toLines(q.y()));
}

} // namespace

double distanceToTrace(const CoilPattern& p, const Vec2& xy) {
  Vec2 q;
  if (!patternAxes(p, xy, q)) return 1e300;
  switch (p.family) {
    case CoilPattern::Family::RectangularLoops: {
      double best = 1e300;
      for (int k = 0; k < p.turns; ++k) {
        const double a = p.innerHalfSize + k * p.pitch;
        if (a > p.halfExtent || a * p.aspect > p.halfExtent) break;
        best = std::min(best, toRectangle(q, a, a * p.aspect));
      }
      return best;
    }
    case CoilPattern::Family::Grid: return gridDistances(p, q).minCoeff();
    case CoilPattern::Family::Spiral: {
      // Archimedean r = r0 + pitch * theta / 2pi over `turns` turns: the radial distance to the
      // nearest winding (exact enough when the pitch is small against the radius).
      const double r = q.norm(), theta = std::atan2(q.y(), q.x());
      const double phase = (theta < 0 ? theta + 2 * M_PI : theta) / (2 * M_PI);
      double best = 1e300;
      for (int n = 0; n < p.turns; ++n) best = std::min(best, std::abs(r - (p.innerHalfSize + p.pitch * (n + phase))));
      return best;
    }
  }
  return 1e300;
}

cv::Mat coilLineIntegral(const CoilPattern& p, const CArmCamera& cam, const Mat4& FGToSource) {
  const std::string problem = rigidTransformProblem(FGToSource);
  if (!problem.empty()) throw InputError("coil pattern: FGToSource is not rigid: " + problem);
  if (!(p.traceWidthMm > 0) || !(p.pitch > 0) || !(p.lineIntegral >= 0) || p.turns < 1 || !(p.halfExtent > 0))
    throw InputError("coil pattern: need trace width > 0, pitch > 0, line integral >= 0, turns >= 1, extent > 0");
  const Mat4 sourceToFG = invertRigid(FGToSource);
  const Mat3 R = sourceToFG.topLeftCorner<3, 3>();
  const Vec3 focal = sourceToFG.topRightCorner<3, 1>();
  const double radius = 0.5 * p.traceWidthMm, mu = p.lineIntegral / p.traceWidthMm;
  cv::Mat L(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < cam.height(); ++v) {
    float* row = L.ptr<float>(v);
    for (int u = 0; u < cam.width(); ++u) {
      const Vec3 d = R * cam.detectorPoint(u, v);
      if (std::abs(d.z()) < 1e-12) continue;
      const double t = (p.planeZ - focal.z()) / d.z();
      if (t <= 0 || t >= 1) continue;
      const Vec3 x = focal + t * d;
      const double cosTheta = std::abs(d.normalized().z());
      auto chord = [&](double dist) { return dist < radius ? 2 * std::sqrt(radius * radius - dist * dist) : 0.0; };
      if (p.family == CoilPattern::Family::Grid) {
        // The two line families lie on two layers of the winding board: where they cross,
        // both traces are in the ray's way and their line integrals add.
        Vec2 q;
        if (!patternAxes(p, x.head<2>(), q)) continue;
        const Vec2 dd = gridDistances(p, q);
        const double L = chord(dd.x()) + chord(dd.y());
        if (L > 0) row[u] = static_cast<float>(mu * L / std::max(cosTheta, 0.2));
        continue;
      }
      const double dist = distanceToTrace(p, x.head<2>());
      if (dist >= radius) continue;
      row[u] = static_cast<float>(mu * chord(dist) / std::max(cosTheta, 0.2));
    }
  }
  return L;
}

CoilPattern randomCoilPattern(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  CoilPattern p;
  p.family = static_cast<CoilPattern::Family>(std::min(2, int(3 * U(rng))));
  p.traceWidthMm = 0.3 + 1.2 * U(rng);
  p.lineIntegral = 0.01 + 0.09 * U(rng);
  p.planeZ = -15 * U(rng);
  p.centre = Vec2(30 * U(rng) - 15, 30 * U(rng) - 15);
  p.rotationDeg = 360 * U(rng);
  p.pitch = 6 + 10 * U(rng);
  p.innerHalfSize = 8 + 15 * U(rng);
  p.aspect = 0.6 + 0.8 * U(rng);
  p.turns = 2 + std::min(4, int(5 * U(rng)));
  return p;
}

} // namespace mtfn

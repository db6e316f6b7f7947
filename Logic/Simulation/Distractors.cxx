#include "Simulation/Distractors.h"

#include "Core/Error.h"

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

/// Chord (mm) through a cylinder of radius r at distance d (mm) from its axis.
double chord(double r, double d) { return d < r ? 2 * std::sqrt(r * r - d * d) : 0.0; }

/// Distance from p to the segment a-b, and the position along it (0 at a, 1 at b).
double toSegment(const Vec2& p, const Vec2& a, const Vec2& b, double* t = nullptr) {
  const Vec2 ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  if (t) *t = s;
  return (p - (a + s * ab)).norm();
}

/// One distractor's line integral at detector point p (mm, relative to its centre uv).
double lineIntegralAt(const Distractor& d, const Vec2& p) {
  const double a = d.angleDeg * M_PI / 180;
  const Vec2 axis(std::cos(a), std::sin(a));
  switch (d.kind) {
    case Distractor::Kind::Needle: {
      // Shaft from the tip (origin) along the axis; the bevel tapers the radius to zero over
      // three diameters at the tip.
      const double r = 0.5 * d.diameterMm, along = p.dot(axis), across = std::abs(p.x() * axis.y() - p.y() * axis.x());
      if (along < 0 || along > d.lengthMm) return 0;
      const double taper = std::min(1.0, along / (3 * d.diameterMm));
      return d.mu * chord(r * taper, across);
    }
    case Distractor::Kind::EcgElectrode: {
      // The snap: a torus (ring of radius R, tube radius w / 2) seen face on, a button of
      // half the ring's diameter and a wire's thickness, and the lead wire leaving along the axis.
      const double R = 0.5 * d.diameterMm, w = 0.5 * d.wireMm, rho = p.norm();
      double L = chord(w, std::abs(rho - R)) + (rho < 0.5 * R ? d.wireMm : 0.0);
      L += chord(w, toSegment(p, R * axis, (R + d.lengthMm) * axis));
      return d.mu * L;
    }
    case Distractor::Kind::StentWires: {
      // A tube of diameter D along the axis, its wires two helical families at +-45 deg
      // projected as two crossing line families (front and back walls), pitch D / 2.
      const double along = p.dot(axis), across = p.x() * axis.y() - p.y() * axis.x();
      const double D = d.diameterMm, half = 0.5 * d.lengthMm;
      if (std::abs(along) > half || std::abs(across) > 0.5 * D) return 0;
      const double pitch = 0.5 * D, w = 0.5 * d.wireMm;
      auto toFamily = [&](double s) { return std::abs(s - pitch * std::round(s / pitch)) / std::sqrt(2.0); };
      // The wall is seen obliquely near the tube's edges: the chord lengthens as 1/cos.
      const double x = std::clamp(2 * across / D, -0.95, 0.95), stretch = 1 / std::sqrt(1 - x * x);
      return d.mu * stretch * (chord(w, toFamily(along + across)) + chord(w, toFamily(along - across)));
    }
    case Distractor::Kind::MetalBead: return d.mu * chord(0.5 * d.diameterMm, p.norm());
  }
  return 0;
}

/// The image-space reach of a distractor (mm from uv), for the pixel loop's bounds.
double reachMm(const Distractor& d) {
  switch (d.kind) {
    case Distractor::Kind::Needle: return d.lengthMm + d.diameterMm;
    case Distractor::Kind::EcgElectrode: return 0.5 * d.diameterMm + d.lengthMm + d.wireMm;
    case Distractor::Kind::StentWires: return 0.5 * std::hypot(d.lengthMm, d.diameterMm) + d.wireMm;
    case Distractor::Kind::MetalBead: return 0.5 * d.diameterMm;
  }
  return 0;
}

} // namespace

const char* distractorKindName(Distractor::Kind k) {
  switch (k) {
    case Distractor::Kind::Needle: return "needle";
    case Distractor::Kind::EcgElectrode: return "ecg_electrode";
    case Distractor::Kind::StentWires: return "stent_wires";
    case Distractor::Kind::MetalBead: return "metal_bead";
  }
  return "?";
}

cv::Mat distractorLineIntegral(const std::vector<Distractor>& ds, const CArmCamera& cam) {
  cv::Mat L(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
  const double su = cam.pixelSpacing().x(), sv = cam.pixelSpacing().y();
  constexpr int sub = 3; // sub-pixel samples per axis: the wires are thinner than a pixel
  for (const Distractor& d : ds) {
    if (!(d.diameterMm > 0) || !(d.lengthMm >= 0) || !(d.wireMm > 0) || !(d.mu >= 0))
      throw InputError(std::string("distractor ") + distractorKindName(d.kind) + ": sizes must be > 0 and mu >= 0");
    const double reach = reachMm(d);
    const int u0 = std::max(0, int(std::floor(d.uv.x() - reach / su))),
              u1 = std::min(cam.width() - 1, int(std::ceil(d.uv.x() + reach / su)));
    const int v0 = std::max(0, int(std::floor(d.uv.y() - reach / sv))),
              v1 = std::min(cam.height() - 1, int(std::ceil(d.uv.y() + reach / sv)));
    for (int v = v0; v <= v1; ++v) {
      float* row = L.ptr<float>(v);
      for (int u = u0; u <= u1; ++u) {
        double sum = 0;
        for (int a = 0; a < sub; ++a)
          for (int b = 0; b < sub; ++b) {
            const Vec2 p((u + (a + 0.5) / sub - 0.5 - d.uv.x()) * su, (v + (b + 0.5) / sub - 0.5 - d.uv.y()) * sv);
            sum += lineIntegralAt(d, p);
          }
        row[u] += float(sum / (sub * sub));
      }
    }
  }
  return L;
}

std::vector<Distractor> randomDistractors(std::mt19937_64& rng, Distractor::Kind kind, int count,
                                          const CArmCamera& cam) {
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Distractor> out;
  for (int n = 0; n < count; ++n) {
    Distractor d;
    d.kind = kind;
    d.uv = Vec2(60 + (cam.width() - 120) * U(rng), 60 + (cam.height() - 120) * U(rng));
    d.angleDeg = 360 * U(rng);
    switch (kind) {
      case Distractor::Kind::Needle:
        d.diameterMm = 0.9 + 1.2 * U(rng);
        d.lengthMm = 50 + 70 * U(rng);
        break;
      case Distractor::Kind::EcgElectrode:
        d.diameterMm = 8 + 6 * U(rng);
        d.wireMm = 0.5 + 0.5 * U(rng);
        d.lengthMm = 40 + 60 * U(rng);
        break;
      case Distractor::Kind::StentWires:
        d.diameterMm = 3 + 7 * U(rng);
        d.lengthMm = 15 + 25 * U(rng);
        d.wireMm = 0.1 + 0.15 * U(rng);
        d.mu = 1.5; // nitinol / cobalt-chromium struts
        break;
      case Distractor::Kind::MetalBead: d.diameterMm = 1 + 7 * U(rng); break;
    }
    out.push_back(d);
  }
  return out;
}

} // namespace mtfn

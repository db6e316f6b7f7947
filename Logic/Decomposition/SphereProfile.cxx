#include "Decomposition/SphereProfile.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace mtfn {
namespace {

constexpr double kMaxKappa = 0.3, kKappaStep = 0.01, kTStep = 0.0025;
constexpr int kKappas = 31;                                // 0 .. 0.3
constexpr int kTs = int((1 + 6 * kMaxKappa) / kTStep) + 2; // 0 .. 2.8 and a zero beyond
constexpr int kNodes = 24;

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre polynomial).
struct GaussLegendre {
  std::array<double, kNodes> x{}, w{};
  GaussLegendre() {
    for (int i = 0; i < kNodes; ++i) {
      double z = std::cos(M_PI * (i + 0.75) / (kNodes + 0.5)), dp = 1;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = z;
        for (int k = 2; k <= kNodes; ++k) {
          const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = kNodes * (z * p1 - p0) / (z * z - 1);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-15) break;
      }
      x[i] = z;
      w[i] = 2 / ((1 - z * z) * dp * dp);
    }
  }
};

/// The unit ball convolved with a 3D Gaussian of sigma kappa, at distance r from its centre.
double blurredBall(double r, double kappa) {
  const double s = kappa * std::sqrt(2.0);
  const double a = 0.5 * (std::erf((1 - r) / s) + std::erf((1 + r) / s));
  if (r < 1e-6) // the limit r -> 0 of the second term
    return a - std::sqrt(2 / M_PI) / kappa * std::exp(-1 / (2 * kappa * kappa));
  const double e =
      std::exp(-(1 - r) * (1 - r) / (2 * kappa * kappa)) - std::exp(-(1 + r) * (1 + r) / (2 * kappa * kappa));
  return a - kappa / (r * std::sqrt(2 * M_PI)) * e;
}

struct Table {
  std::vector<float> p; // [kappa][t]
  Table() : p(size_t(kKappas) * kTs) {
    for (int k = 0; k < kKappas; ++k)
      for (int i = 0; i < kTs; ++i)
        p[size_t(k) * kTs + i] = float(blurredSphereProfileExact(i * kTStep, k * kKappaStep));
  }
};

const Table& table() {
  static const Table t; // C++11 guarantees a thread-safe one-time construction
  return t;
}

} // namespace

double maxKappa() { return kMaxKappa; }

double blurredSphereProfileExact(double t, double kappa) {
  t = std::abs(t);
  if (kappa <= 1e-9) return t < 1 ? 2 * std::sqrt(1 - t * t) : 0.0;
  const double outer = 1 + 6 * kappa, inner = 1 - 6 * kappa;
  if (t >= outer) return 0.0;
  static const GaussLegendre gl;
  // Along the ray the blurred ball is 1 (to 1e-9) while r < 1 - 6 kappa: that part is its
  // length; the transition is integrated by quadrature.
  double z0 = 0, sum = 0;
  if (inner > 0 && t < inner) {
    z0 = std::sqrt(inner * inner - t * t);
    sum = z0;
  }
  const double z1 = std::sqrt(outer * outer - t * t), h = 0.5 * (z1 - z0), m = 0.5 * (z1 + z0);
  for (int i = 0; i < kNodes; ++i) {
    const double z = m + h * gl.x[i];
    sum += h * gl.w[i] * blurredBall(std::sqrt(t * t + z * z), kappa);
  }
  return 2 * sum;
}

double blurredSphereProfile(double t, double kappa, double* dt, double* dkappa) {
  const Table& tab = table();
  t = std::abs(t);
  kappa = std::clamp(kappa, 0.0, kMaxKappa);
  const double fk = kappa / kKappaStep, ft = t / kTStep;
  const int k0 = std::min(int(fk), kKappas - 2), i0 = int(ft);
  if (i0 >= kTs - 1) {
    if (dt) *dt = 0;
    if (dkappa) *dkappa = 0;
    return 0.0;
  }
  const double a = fk - k0, b = ft - i0;
  const float* r0 = &tab.p[size_t(k0) * kTs + i0];
  const float* r1 = r0 + kTs;
  const double p00 = r0[0], p01 = r0[1], p10 = r1[0], p11 = r1[1];
  const double lo = p00 + b * (p01 - p00), hi = p10 + b * (p11 - p10);
  if (dt) *dt = ((1 - a) * (p01 - p00) + a * (p11 - p10)) / kTStep;
  if (dkappa) *dkappa = (hi - lo) / kKappaStep;
  return lo + a * (hi - lo);
}

} // namespace mtfn

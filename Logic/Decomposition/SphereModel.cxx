#include "Decomposition/SphereModel.h"

#include "Decomposition/SphereProfile.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

namespace mtfn {

double SphereModel::at(double u, double v) const {
  if (!(radiusPx > 0)) return 0.0;
  const double rho = std::hypot(u - centre.x(), v - centre.y());
  return amplitude * radiusPx * blurredSphereProfile(rho / radiusPx, sigmaPx / radiusPx);
}

void addSphereModel(cv::Mat& image, const SphereModel& m, double scale) {
  const double reach = m.reachPx();
  const int x0 = std::max(0, int(std::floor(m.centre.x() - reach))),
            x1 = std::min(image.cols - 1, int(std::ceil(m.centre.x() + reach)));
  const int y0 = std::max(0, int(std::floor(m.centre.y() - reach))),
            y1 = std::min(image.rows - 1, int(std::ceil(m.centre.y() + reach)));
  for (int y = y0; y <= y1; ++y) {
    float* row = image.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) row[x] += float(scale * m.at(x, y));
  }
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

} // namespace

SphereFit fitSphereModel(const cv::Mat& image, const SphereModel& start, const SphereFitOptions& o) {
  SphereFit fit;
  fit.model = start;
  const Vec2 ref = start.centre;
  const double R0 = start.radiusPx;
  if (!(R0 > 0) || image.type() != CV_32FC1) return fit;
  const double reach = start.reachPx() + o.marginPx;
  const int x0 = std::max(0, int(std::floor(ref.x() - reach))),
            x1 = std::min(image.cols - 1, int(std::ceil(ref.x() + reach)));
  const int y0 = std::max(0, int(std::floor(ref.y() - reach))),
            y1 = std::min(image.rows - 1, int(std::ceil(ref.y() + reach)));
  std::vector<double> pu, pv, val;
  for (int y = y0; y <= y1; ++y) {
    const float* row = image.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) {
      const double du = x - ref.x(), dv = y - ref.y();
      if (du * du + dv * dv > reach * reach) continue;
      pu.push_back(du);
      pv.push_back(dv);
      val.push_back(row[x]);
    }
  }
  const size_t n = val.size();
  if (n < 30) return fit;

  // q = cx, cy (relative to ref), R, sigma, a, b0, bu, bv. The linear part starts from a
  // plane through the window's outer pixels and the amplitude that matches its centre.
  Eigen::Matrix<double, 8, 1> q;
  {
    std::vector<double> ring, core;
    for (size_t i = 0; i < n; ++i) {
      const double r = std::hypot(pu[i], pv[i]);
      if (r > start.reachPx()) ring.push_back(val[i]);
      if (r < 0.3 * R0) core.push_back(val[i]);
    }
    const double b0 = median(ring), c = core.empty() ? b0 : median(core);
    const double a = start.amplitude > 0 ? start.amplitude : std::max(1e-4, (c - b0) / (2 * R0));
    q << start.centre.x() - ref.x(), start.centre.y() - ref.y(), R0, start.sigmaPx, a, b0, 0, 0;
  }
  const bool fitSigma = o.fitSigma;
  std::vector<double> r(n), w(n, 1.0), ab(n);
  // The profile and its partial derivatives at each pixel, from the residuals' pass, for
  // the normal equations' pass.
  std::vector<double> P(n), Pt(n), Pk(n), rhoOf(n);
  double scale = 0;
  for (int iter = 0; iter < o.iterations; ++iter) {
    // Residuals at q; from the third iteration Tukey weights on the residuals' robust scale.
    const double R = q[2], sg = std::max(q[3], 0.05), a = q[4], invR = 1 / R, kappa = sg / R;
    for (size_t i = 0; i < n; ++i) {
      const double du = pu[i] - q[0], dv = pv[i] - q[1], rho = std::sqrt(du * du + dv * dv);
      rhoOf[i] = rho;
      P[i] = blurredSphereProfile(rho * invR, kappa, &Pt[i], &Pk[i]);
      r[i] = val[i] - (a * R * P[i] + q[5] + q[6] * pu[i] + q[7] * pv[i]);
      ab[i] = std::abs(r[i]);
    }
    scale = std::max(1.4826 * median(ab), 1e-6 * std::abs(a * R) + 1e-9);
    if (iter >= 2) {
      const double c = 4.685 * scale;
      for (size_t i = 0; i < n; ++i) {
        const double z = r[i] / c;
        w[i] = std::abs(z) < 1 ? (1 - z * z) * (1 - z * z) : 0.0;
      }
    }
    // The normal equations by hand (the upper triangle of J^T W J): Eigen's rank update of
    // a fixed 8 x 8 is not inlined and cost most of the fit.
    double h[8][8] = {}, gg[8] = {};
    for (size_t i = 0; i < n; ++i) {
      const double wi = w[i];
      if (wi <= 0) continue;
      const double du = pu[i] - q[0], dv = pv[i] - q[1], rho = rhoOf[i];
      const double t = rho * invR;
      const double inv = rho > 1e-9 ? 1 / rho : 0.0;
      const double J[8] = {-a * Pt[i] * du * inv,
                           -a * Pt[i] * dv * inv,
                           a * (P[i] - t * Pt[i] - kappa * Pk[i]),
                           fitSigma ? a * Pk[i] : 0.0,
                           R * P[i],
                           1,
                           pu[i],
                           pv[i]};
      const double wr = wi * r[i];
      for (int k = 0; k < 8; ++k) {
        const double wj = wi * J[k];
        gg[k] += wr * J[k];
        for (int l = k; l < 8; ++l) h[k][l] += wj * J[l];
      }
    }
    Eigen::Matrix<double, 8, 8> Hf;
    Eigen::Matrix<double, 8, 1> g;
    for (int k = 0; k < 8; ++k) {
      g[k] = gg[k];
      for (int l = k; l < 8; ++l) Hf(k, l) = Hf(l, k) = h[k][l];
    }
    if (!fitSigma) Hf(3, 3) = 1;
    if (o.radiusPrior > 0) {
      // In the units of the (unit-weight) squared residuals: noise^2 / sigma_R^2.
      const double lam = scale * scale / std::pow(o.radiusPrior * R0, 2);
      Hf(2, 2) += lam;
      g[2] += lam * (R0 - q[2]);
    }
    if (o.centrePriorPx > 0) {
      const double lam = scale * scale / (o.centrePriorPx * o.centrePriorPx);
      const Vec2 c0 = start.centre - ref;
      for (int k = 0; k < 2; ++k) {
        Hf(k, k) += lam;
        g[k] += lam * (c0[k] - q[k]);
      }
    }
    Hf.diagonal() *= 1.0 + 1e-6;
    const Eigen::Matrix<double, 8, 1> step = Hf.ldlt().solve(g);
    if (!step.allFinite()) return fit;
    // Damped: at most a quarter radius per step in position and size, a third of sigma.
    const double lim = 0.25 * q[2];
    const double mv = std::max({std::abs(step[0]), std::abs(step[1]), std::abs(step[2]), 0.75 * std::abs(step[3])});
    q += mv > lim ? (lim / mv) * step : step;
    q[3] = std::clamp(q[3], 0.2, maxKappa() * q[2]);
    if (!(q[2] > 0.5 * R0 && q[2] < 1.6 * R0) || !(q[4] > 0) || std::hypot(q[0], q[1]) > R0) return fit;
    // Tukey's weights move a noisy fit by a few hundredths of a pixel per iteration; a step
    // under 0.005 px changes the subtracted model by nothing the image can show.
    if (mv < 5e-3 && iter >= 3) {
      fit.converged = true;
      break;
    }
    if (iter + 1 == o.iterations) fit.converged = mv < 0.05;
  }
  fit.model.centre = ref + Vec2(q[0], q[1]);
  fit.model.radiusPx = q[2];
  fit.model.sigmaPx = q[3];
  fit.model.amplitude = q[4];
  fit.noise = scale;
  double s2 = 0;
  int ni = 0;
  for (size_t i = 0; i < n; ++i) {
    const double du = pu[i] - q[0], dv = pv[i] - q[1];
    if (du * du + dv * dv >= q[2] * q[2]) continue;
    const double rho = std::hypot(du, dv);
    const double e =
        val[i] - (q[4] * q[2] * blurredSphereProfile(rho / q[2], q[3] / q[2]) + q[5] + q[6] * pu[i] + q[7] * pv[i]);
    s2 += e * e;
    ++ni;
  }
  fit.rmsInside = ni ? std::sqrt(s2 / ni) : 0.0;
  return fit;
}

} // namespace mtfn

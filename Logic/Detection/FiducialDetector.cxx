#include "Detection/FiducialDetector.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Detection/FloatLanes.h"
#include "Detection/SphereFitKernels.h"
#include "Detection/TracePattern.h"
#include "Geometry/ImageLevels.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace mtfn {

namespace {

/// Median and robust sigma (1.4826 MAD) of an image, from a subsample (every `stride`-th
/// pixel in each direction) for speed.
void robustStats(const cv::Mat& img, double& median, double& sigma, int stride = 2) {
  std::vector<float> v(size_t((img.rows + stride - 1) / stride) * size_t((img.cols + stride - 1) / stride));
  size_t n = 0;
  for (int r = 0; r < img.rows; r += stride) {
    const float* p = img.ptr<float>(r);
    for (int c = 0; c < img.cols; c += stride) v[n++] = p[c];
  }
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  median = *mid;
  for (float& x : v) x = std::abs(x - static_cast<float>(median));
  std::nth_element(v.begin(), mid, v.end());
  sigma = 1.4826 * *mid;
}

/// Centroid and apparent diameter of one blob at full resolution. The local background is
/// a plane fitted to the ring around the blob. The diameter comes from the second moment
/// (a sphere's chord profile sqrt(R^2 - rho^2) has <rho^2> = 0.4 R^2); the centre from a
/// centroid weighted by the profile itself, iterated: with quantum noise of the order of
/// the sphere's contrast, a plain centroid lets far pixels' noise dominate, while the
/// profile-weighted one is close to the matched-filter estimate and, both being
/// symmetric, still unbiased.
bool refineBlob(const cv::Mat& L, Vec2 centre, double diameter, FiducialDetection& out) {
  // Each row's pixels within `r` of the centre lie in [first, last] (one pixel of margin,
  // the per-pixel tests decide): the loops skip the square's corners.
  auto span = [&](int y, double r, int x0, int x1, int& first, int& last) {
    const double dv = y - centre.y(), h = std::sqrt(std::max(0.0, r * r - dv * dv));
    first = std::max(x0, int(std::floor(centre.x() - h)) - 1);
    last = std::min(x1, int(std::ceil(centre.x() + h)) + 1);
  };
  for (int iter = 0; iter < 6; ++iter) {
    const double rIn = 0.5 * diameter + 2.5, rOut = rIn + 3.0, rIn2 = rIn * rIn, rOut2 = rOut * rOut;
    const int x0 = int(std::floor(centre.x() - rOut)), x1 = int(std::ceil(centre.x() + rOut));
    const int y0 = int(std::floor(centre.y() - rOut)), y1 = int(std::ceil(centre.y() + rOut));
    if (x0 < 0 || y0 < 0 || x1 >= L.cols || y1 >= L.rows) return false; // touches the image edge
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int y = y0; y <= y1; ++y) {
      const float* row = L.ptr<float>(y);
      int first, last;
      span(y, rOut, x0, x1, first, last);
      for (int x = first; x <= last; ++x) {
        const double du = x - centre.x(), dv = y - centre.y(), r2 = du * du + dv * dv;
        if (r2 <= rIn2 || r2 > rOut2) continue;
        const Eigen::Vector3d f(1, du, dv);
        A += f * f.transpose();
        b += f * row[x];
      }
    }
    const Eigen::Vector3d plane = A.ldlt().solve(b);
    const double R = 0.5 * diameter;
    double w = 0, s2 = 0, suu = 0, svv = 0, suv = 0, kw = 0, ku = 0, kv = 0;
    for (int y = y0; y <= y1; ++y) {
      const float* row = L.ptr<float>(y);
      int first, last;
      span(y, rIn, x0, x1, first, last);
      for (int x = first; x <= last; ++x) {
        const double du = x - centre.x(), dv = y - centre.y(), r2 = du * du + dv * dv;
        if (r2 > rIn * rIn) continue;
        // Signed: clipping negative noise would bias both size and centre.
        const double v = row[x] - (plane[0] + plane[1] * du + plane[2] * dv);
        w += v;
        s2 += v * r2;
        const double K = r2 < R * R ? std::sqrt(1.0 - r2 / (R * R)) : 0.0;
        kw += K * v;
        ku += K * v * du;
        kv += K * v * dv;
        // Profile-weighted second moments for the shape: far less noisy than plain ones.
        suu += K * v * du * du;
        svv += K * v * dv * dv;
        suv += K * v * du * dv;
      }
    }
    if (w <= 0 || kw <= 0) return false;
    const double m2 = s2 / w;
    Eigen::Matrix2d cov;
    cov << suu / kw, suv / kw, suv / kw, svv / kw;
    const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
    out.elongation = ev[0] > 0 ? std::sqrt(ev[1] / ev[0]) : 1e9;
    out.diameterPx = 2.0 * std::sqrt(std::max(m2, 0.0) / 0.4);
    out.strength = w;
    const Vec2 step(ku / kw, kv / kw);
    centre += step;
    out.uv = centre;
    // The size estimate steers the window; keep it within reason of the candidate's.
    diameter = std::clamp(out.diameterPx, 0.5 * diameter, 1.5 * diameter);
    if (step.norm() < 1e-3) break;
  }
  return std::isfinite(out.uv.x()) && out.diameterPx > 0;
}

/// One sphere fit's pixels (window coordinates relative to the fit's reference point, px;
/// values above the background), padded to whole lane groups with zero-weight pixels.
struct FitPixels {
  std::vector<float> u, v, val, w, valid; ///< w: the last iteration's robust weights
  size_t n = 0;                           ///< real pixels (the rest is padding)
  void pad() {
    n = val.size();
    valid.assign(n, 1.0f);
    const size_t padded = (n + sphere_fit::kPad - 1) / sphere_fit::kPad * sphere_fit::kPad;
    for (std::vector<float>* a : {&u, &v, &val, &valid}) a->resize(padded, 0.0f);
    w.assign(padded, 0.0f);
  }
  sphere_fit::Pixels view() { return {u.data(), v.data(), val.data(), valid.data(), w.data(), val.size()}; }
};

/// Robust least-squares fit of one sphere's projection to a (lightly smoothed) window:
/// model A g(|x - c| / R) + plane, g(t) = sqrt(1 - t^2 + e^2) - e inside the rim (the chord
/// profile with its infinite rim slope softened, as the focal spot and the smoothing do),
/// fitted by Gauss-Newton with Cauchy weights re-estimated from the residuals' robust
/// scale (IRLS). The anatomy under a sphere is piecewise flat with sharp steps (vertebral
/// bodies, end plates, the frame's plates): no smooth background models it, and any
/// background filter (box mean, top-hat, openings) leaves part of a step or of the sphere
/// beside it, which moves a centroid by pixels. Here the pixels across a step from the
/// plane's side are outliers and lose their weight, and the sphere's known shape (sharp
/// circular rim, chord profile) fixes its centre from the part that remains. `noise` is
/// the window's noise sigma, which sets the weights' scale (the residuals' own spread
/// would grow with the step they should reject). `priorR` > 0 ties the radius to it
/// (sigma 4%: the two layers differ by ~10%), so that a band beside the sphere cannot be
/// explained by a larger sphere. Returns false
/// when the fit leaves the window or the blob vanishes.
bool fitSphere(const cv::Mat& W, const std::vector<double>& bgU, const std::vector<double>& bgV, const cv::Mat& traceBg,
               Vec2 c, double R, double noise, double priorR, FiducialDetection& out) {
  constexpr double e = 0.2;
  const Vec2 ref = c;
  const int reach = int(std::ceil(R + 6));
  const int x0 = int(std::floor(ref.x())) - reach, x1 = int(std::ceil(ref.x())) + reach;
  const int y0 = int(std::floor(ref.y())) - reach, y1 = int(std::ceil(ref.y())) + reach;
  if (x0 < 0 || y0 < 0 || x1 >= W.cols || y1 >= W.rows) return false; // touches the image edge
  // The window's pixels within `reach`, above the background f(u) + h(v), in flat float
  // arrays padded to whole lane groups (the loops below run over them ~12 times per fit).
  FitPixels px;
  const size_t cap = size_t(x1 - x0 + 1) * size_t(y1 - y0 + 1) + sphere_fit::kPad;
  // Filled by index, not push_back: its calls in this loop cost as much as the fit's prep.
  px.u.resize(cap);
  px.v.resize(cap);
  px.val.resize(cap);
  size_t np = 0, nr = 0;
  const double r2max = double(reach) * reach;
  // Every pixel: sampling the smoothed window every second pixel biases the centre of a
  // sharp-rimmed blob by a tenth of a pixel (aliasing).
  // Start: plane = median of the outer ring, amplitude = centre above it.
  std::vector<double> ring(cap);
  double centreSum = 0;
  int centreN = 0;
  const double ring2 = (R + 2) * (R + 2), centre2 = 0.09 * R * R;
  for (int y = y0; y <= y1; ++y) {
    const float* row = W.ptr<float>(y);
    const double dv = y - ref.y(), hv = bgV[y];
    const double* tb = traceBg.empty() ? nullptr : traceBg.ptr<double>(y);
    for (int x = x0; x <= x1; ++x) {
      const double du = x - ref.x(), r2 = du * du + dv * dv;
      if (r2 > r2max) continue;
      const double v = double(row[x]) - (bgU[x] + hv) - (tb ? tb[x] : 0.0);
      px.u[np] = float(du);
      px.v[np] = float(dv);
      px.val[np++] = float(v);
      if (r2 > ring2) ring[nr++] = v;
      if (r2 < centre2) {
        centreSum += v;
        ++centreN;
      }
    }
  }
  if (nr == 0 || centreN == 0) return false;
  ring.resize(nr);
  for (std::vector<float>* a : {&px.u, &px.v, &px.val}) a->resize(np);
  px.pad();
  std::nth_element(ring.begin(), ring.begin() + ring.size() / 2, ring.end());
  Eigen::Matrix<double, 7, 1> q; // cx, cy (relative to ref), R, A, b0, bu, bv
  q << c.x() - ref.x(), c.y() - ref.y(), R, centreSum / centreN - ring[ring.size() / 2], ring[ring.size() / 2], 0, 0;
  if (!(q[3] > 0)) q[3] = 1e-3;
  // At most 12 iterations (8 Cauchy, then Tukey): beyond that the Tukey steps mostly
  // swap pixels in and out at the weights' edge, moving the centre by under 0.01 px; with
  // 20 the per-view matched counts and pose RMS (Docs/Pose.md) were the same.
  for (int iter = 0; iter < 12; ++iter) {
    // Cauchy weights first (they forgive a poor start), then Tukey's biweight, which gives
    // the pixels across a step no weight at all. Their scale is the noise's, not the
    // residuals' own spread (which would grow with the step they should reject).
    const bool tukey = iter >= 8;
    const double cs = (tukey ? 4.685 : 2.4) * std::max(noise, 0.02 * std::abs(q[3]) + 1e-9);
    double H[7][7], g[7];
    sphere_fit::normalEquations(px.view(), q.data(), e, 1 / cs, tukey, H, g);
    Eigen::Matrix<double, 7, 7> Hm;
    for (int a = 0; a < 7; ++a)
      for (int bb = a; bb < 7; ++bb) Hm(a, bb) = Hm(bb, a) = H[a][bb];
    Eigen::Matrix<double, 7, 1> b = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(g);
    if (priorR > 0) {
      // Prior in the units of the weighted squared residuals: noise^2 / sigma_R^2.
      const double sR = 0.04 * priorR, lam = 30 * std::pow(std::max(noise, 0.02 * std::abs(q[3])), 2) / (sR * sR);
      Hm(2, 2) += lam;
      b[2] += lam * (priorR - q[2]);
    }
    Hm.diagonal() *= 1.0 + 1e-6;
    const Eigen::Matrix<double, 7, 1> step = Hm.ldlt().solve(b);
    if (!step.allFinite()) return false;
    // Damped: never more than a quarter radius per step in position or size.
    const double lim = 0.25 * q[2], mv = std::max({std::abs(step[0]), std::abs(step[1]), std::abs(step[2])});
    q += mv > lim ? (lim / mv) * step : step;
    if (!(q[2] > 0.5 * R && q[2] < 1.6 * R) || !(q[3] > 0) || q[0] * q[0] + q[1] * q[1] > R * R) return false;
    if (mv < 1e-3 && iter >= 10) break;
  }
  out.uv = ref + Vec2(q[0], q[1]);
  out.diameterPx = 2 * q[2];
  // The sphere's integral above the plane: A times the volume under g (2/3 pi R^2 for e = 0).
  out.strength = q[3] * (2.0 / 3.0) * M_PI * q[2] * q[2];
  // Elongation from the robustly weighted, profile-weighted second moments of the data
  // above the plane: two merged spheres fit one disc badly and leave an elongated excess.
  double suu = 0, svv = 0, suv = 0, sw = 0;
  const double iR2 = 1 / (q[2] * q[2]);
  for (size_t i = 0; i < px.n; ++i) {
    const double pu = px.u[i], pv = px.v[i];
    const double du = pu - q[0], dv = pv - q[1], t2 = (du * du + dv * dv) * iR2;
    if (t2 >= 1) continue;
    const double v = px.w[i] * std::sqrt(1 - t2) * (px.val[i] - (q[4] + q[5] * pu + q[6] * pv));
    suu += v * du * du;
    svv += v * dv * dv;
    suv += v * du * dv;
    sw += v;
  }
  if (!(sw > 0)) return false;
  Eigen::Matrix2d cov;
  cov << suu / sw, suv / sw, suv / sw, svv / sw;
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
  out.elongation = ev[0] > 0 ? std::sqrt(ev[1] / ev[0]) : 1e9;
  return std::isfinite(out.uv.x());
}

/// 1 where a window's pixel is outside the disc of radius `r` about `c` and outside the
/// `others` discs (CV_8U): the pixels the background fits below use.
cv::Mat outsideDiscs(const cv::Size& size, const Vec2& c, double r,
                     const std::vector<std::pair<Vec2, double>>& others) {
  cv::Mat use(size, CV_8U, cv::Scalar(1));
  auto carve = [&](const Vec2& p, double radius) {
    cv::circle(use, cv::Point(int(std::lround(p.x())), int(std::lround(p.y()))), int(std::ceil(radius)), cv::Scalar(0),
               cv::FILLED);
  };
  for (const auto& [p, radius] : others) carve(p, radius);
  carve(c, r);
  return use;
}

/// Background under a disc from the pixels around it, as a sum f(u) + h(v) of a function
/// of the column and one of the row, fitted by alternating means (backfitting) on the
/// window's pixels outside the disc of radius `r` about `c` and outside the `others`
/// discs (neighbouring spheres). The anatomy behind the frame is piecewise flat with
/// straight steps along the image axes (vertebral bodies and end plates of a supine
/// patient under the C-arm's two rotations, the frame's plates): a horizontal band is an
/// h(v), a vertical edge an f(u), a slope both. Every row and every column through the
/// disc has pixels outside it on both sides, so the background under the sphere is
/// interpolated from its own row and column rather than from a plane or a filter that the
/// sphere or a step beside it distorts.
///
/// The masked means need no pass over the window per iteration: with the row sums and
/// counts of the used pixels fixed, a row's sum of f over its used pixels is the total of
/// f less its carved runs (prefix sums), and likewise for the columns.
void separableBackground(const cv::Mat& W, const Vec2& c, double r, const std::vector<std::pair<Vec2, double>>& others,
                         std::vector<double>& f, std::vector<double>& h) {
  const cv::Mat use = outsideDiscs(W.size(), c, r, others);
  const int nx = W.cols, ny = W.rows;
  std::vector<double> rowSum(ny, 0.0), colSum(nx, 0.0);
  std::vector<int> rowCnt(ny, 0), colCnt(nx, 0);
  // Carved runs [begin, end) of each row and of each column.
  struct Run {
    int line, begin, end;
  };
  std::vector<Run> rowRuns, colRuns;
  std::vector<int> colStart(nx, -1);
  for (int y = 0; y < ny; ++y) {
    const float* row = W.ptr<float>(y);
    const uchar* m = use.ptr<uchar>(y);
    double sum = 0;
    int cnt = 0;
    for (int x = 0; x < nx; ++x) {
      if (!m[x]) continue;
      sum += row[x];
      ++cnt;
      colSum[x] += row[x];
      ++colCnt[x];
    }
    // The runs in a loop of their own: push_back's calls would keep the sums above in memory.
    int start = -1;
    for (int x = 0; x < nx; ++x) {
      if (m[x]) {
        if (start >= 0) rowRuns.push_back({y, start, x}), start = -1;
        if (colStart[x] >= 0) colRuns.push_back({x, colStart[x], y}), colStart[x] = -1;
      } else {
        if (start < 0) start = x;
        if (colStart[x] < 0) colStart[x] = y;
      }
    }
    if (start >= 0) rowRuns.push_back({y, start, nx});
    rowSum[y] = sum;
    rowCnt[y] = cnt;
  }
  for (int x = 0; x < nx; ++x)
    if (colStart[x] >= 0) colRuns.push_back({x, colStart[x], ny});
  f.assign(nx, 0.0);
  h.assign(ny, 0.0);
  std::vector<double> prefix(std::max(nx, ny) + 1, 0.0), used(std::max(nx, ny), 0.0);
  for (int it = 0; it < 8; ++it) {
    // h(v): mean over each row's used pixels of W - f.
    for (int x = 0; x < nx; ++x) prefix[x + 1] = prefix[x] + f[x];
    std::fill(used.begin(), used.begin() + ny, prefix[nx]);
    for (const Run& run : rowRuns) used[run.line] -= prefix[run.end] - prefix[run.begin];
    for (int y = 0; y < ny; ++y) h[y] = rowCnt[y] ? (rowSum[y] - used[y]) / rowCnt[y] : (y > 0 ? h[y - 1] : 0.0);
    // f(u): mean over each column's used pixels of W - h.
    for (int y = 0; y < ny; ++y) prefix[y + 1] = prefix[y] + h[y];
    std::fill(used.begin(), used.begin() + nx, prefix[ny]);
    for (const Run& run : colRuns) used[run.line] -= prefix[run.end] - prefix[run.begin];
    for (int x = 0; x < nx; ++x) f[x] = colCnt[x] ? (colSum[x] - used[x]) / colCnt[x] : (x > 0 ? f[x - 1] : 0.0);
  }
}

/// The background under a disc where traces cross the window (Detection/TracePattern.h):
/// f(u) + h(v) as separableBackground, plus one profile t_k(s_k) across each trace direction
/// theta_k (s_k: the signed distance across it, in half-pixel bins), fitted together by
/// backfitting (alternating means) to the window's pixels outside the disc and the `others`
/// discs. A straight trace is constant along itself, so its profile under the sphere is the
/// one measured beside the sphere on either side; crossings add. With `refine`, each
/// direction (the orientation of the line openings that found it, 15 deg apart) is refined
/// to the angle whose profile (whole-pixel bins) explains most of the pixels' variance,
/// within +-9 deg, and after a first fit once more within +-3 deg on the data less the
/// other components (crossing traces blur each other's profiles); `directions` receives
/// the refined angles. `traceBg` receives sum_k t_k(s_k(x, y)) (CV_64F, the window's size).
void traceBackground(const cv::Mat& W, const Vec2& c, double r, const std::vector<std::pair<Vec2, double>>& others,
                     std::vector<double>& directions, bool refine, std::vector<double>& f, std::vector<double>& h,
                     cv::Mat& traceBg) {
  const cv::Mat use = outsideDiscs(W.size(), c, r, others);
  const int nx = W.cols, ny = W.rows;
  // The used pixels: within 11 px beyond the carved disc (the fit reaches 6 px beyond the
  // sphere; the profiles need room on both sides of it), outside the discs.
  std::vector<int> px, py;
  std::vector<double> value;
  const double reach2 = (r + 11) * (r + 11);
  for (int y = 0; y < ny; ++y) {
    const float* row = W.ptr<float>(y);
    const uchar* m = use.ptr<uchar>(y);
    for (int x = 0; x < nx; ++x)
      if (m[x] && (x - c.x()) * (x - c.x()) + (y - c.y()) * (y - c.y()) <= reach2)
        px.push_back(x), py.push_back(y), value.push_back(row[x]);
  }
  const size_t n = value.size();
  constexpr double binPx = 0.25;
  const double half = 0.5 * std::hypot(nx, ny) + 1;
  const int nBins = int(std::ceil(2 * half / binPx)) + 1;

  auto binOf = [&](double s) { return std::clamp(int((s + half) / binPx), 0, nBins - 1); };
  // How much of the pixels' variance one profile across angle a explains (sum of the bins'
  // squared sums over their counts, the between-bin sum of squares up to a constant).
  std::vector<double> sum(nBins);
  std::vector<int> cnt(nBins);
  // In whole-pixel bins: finer ones fit the noise and the other traces about as well at
  // any angle.
  std::vector<double> data = value; // what the profile explains: the pixels, later less the other components
  auto explained = [&](double a) {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(cnt.begin(), cnt.end(), 0);
    const double cs = std::cos(a), sn = std::sin(a);
    for (size_t i = 0; i < n; ++i) {
      const int b = binOf(std::floor(-sn * (px[i] - 0.5 * nx) + cs * (py[i] - 0.5 * ny)));
      sum[b] += data[i];
      ++cnt[b];
    }
    double score = 0;
    for (int b = 0; b < nBins; ++b)
      if (cnt[b]) score += sum[b] * sum[b] / cnt[b];
    return score;
  };
  // Each direction refined: the best of 1.5 deg steps within +-9 deg, then the vertex of
  // the parabola through it and its neighbours.
  std::vector<double> dirs;
  for (double theta : directions) {
    if (!refine) {
      dirs.push_back(theta);
      continue;
    }
    constexpr double step = 1.5 * M_PI / 180;
    std::vector<double> sc;
    for (int j = -6; j <= 6; ++j) sc.push_back(explained(theta + j * step));
    const int j = int(std::max_element(sc.begin(), sc.end()) - sc.begin());
    double a = theta + (j - 6) * step;
    if (j > 0 && j + 1 < int(sc.size())) {
      const double den = sc[j - 1] - 2 * sc[j] + sc[j + 1];
      if (den < 0) a += 0.5 * step * (sc[j - 1] - sc[j + 1]) / den;
    }
    dirs.push_back(a);
  }
  directions = dirs;
  const int K = int(dirs.size());
  // Backfitting on the model's residual: each component in turn is the mean, per index, of
  // the data less the other components.
  std::vector<std::vector<int>> bin(K, std::vector<int>(n));
  for (int k = 0; k < K; ++k) {
    const double cs = std::cos(dirs[k]), sn = std::sin(dirs[k]);
    for (size_t i = 0; i < n; ++i) bin[k][i] = binOf(-sn * (px[i] - 0.5 * nx) + cs * (py[i] - 0.5 * ny));
  }
  f.assign(nx, 0.0);
  h.assign(ny, 0.0);
  std::vector<std::vector<double>> t(K, std::vector<double>(nBins, 0.0));
  std::vector<double> model(n, 0.0);
  double change = 0; // the largest change of a component this iteration
  auto update = [&](std::vector<double>& comp, const std::vector<int>& index) {
    const int size = int(comp.size());
    std::vector<double> s(size, 0.0);
    std::vector<int> c(size, 0);
    for (size_t i = 0; i < n; ++i) {
      s[index[i]] += value[i] - model[i] + comp[index[i]];
      ++c[index[i]];
    }
    std::vector<double> next(size);
    // Empty rows, columns or bins take their neighbour's value, as separableBackground does.
    for (int j = 0; j < size; ++j) next[j] = c[j] ? s[j] / c[j] : (j > 0 ? next[j - 1] : 0.0);
    for (size_t i = 0; i < n; ++i) model[i] += next[index[i]] - comp[index[i]];
    for (int j = 0; j < size; ++j)
      if (c[j]) change = std::max(change, std::abs(next[j] - comp[j]));
    comp = next;
  };
  // Until no component moves by more than a thousandth of the data's spread (or 16 rounds).
  double lo = 1e300, hi = -1e300;
  for (double v : value) lo = std::min(lo, v), hi = std::max(hi, v);
  auto backfit = [&] {
    for (int it = 0; it < 16; ++it) {
      change = 0;
      update(f, px);
      update(h, py);
      for (int k = 0; k < K; ++k) update(t[k], bin[k]);
      if (it > 0 && change < 1e-3 * (hi - lo)) break;
    }
  };
  backfit();
  if (refine && K > 0) {
    // Each angle once more, on the data less the other components (crossing traces blur
    // each other's profiles), in 0.5 deg steps within +-3 deg; then the fit again.
    for (int k = 0; k < K; ++k) {
      for (size_t i = 0; i < n; ++i) data[i] = value[i] - model[i] + t[k][bin[k][i]];
      constexpr double step = 0.5 * M_PI / 180;
      std::vector<double> sc;
      for (int j = -6; j <= 6; ++j) sc.push_back(explained(dirs[k] + j * step));
      const int j = int(std::max_element(sc.begin(), sc.end()) - sc.begin());
      double a = dirs[k] + (j - 6) * step;
      if (j > 0 && j + 1 < int(sc.size())) {
        const double den = sc[j - 1] - 2 * sc[j] + sc[j + 1];
        if (den < 0) a += 0.5 * step * (sc[j - 1] - sc[j + 1]) / den;
      }
      dirs[k] = a;
      const double cs = std::cos(a), sn = std::sin(a);
      for (size_t i = 0; i < n; ++i) bin[k][i] = binOf(-sn * (px[i] - 0.5 * nx) + cs * (py[i] - 0.5 * ny));
      std::fill(t[k].begin(), t[k].end(), 0.0);
    }
    directions = dirs;
    std::fill(model.begin(), model.end(), 0.0);
    std::fill(f.begin(), f.end(), 0.0);
    std::fill(h.begin(), h.end(), 0.0);
    backfit();
  }
  traceBg = cv::Mat(W.size(), CV_64F, cv::Scalar(0));
  for (int k = 0; k < K; ++k) {
    const double cs = std::cos(dirs[k]), sn = std::sin(dirs[k]);
    for (int y = 0; y < ny; ++y) {
      double* row = traceBg.ptr<double>(y);
      for (int x = 0; x < nx; ++x) row[x] += t[k][binOf(-sn * (x - 0.5 * nx) + cs * (y - 0.5 * ny))];
    }
  }
}

/// A candidate's full-resolution window, lightly smoothed (a symmetric kernel moves no
/// centre) so that noise neither jitters the fit nor biases the size. The smoothing reads
/// the image beyond the window where there is one, so a window's pixels do not depend on
/// its size.
struct BlobWindow {
  cv::Mat smooth, raw;
  cv::Mat forCentroid;                 ///< smooth less the coarse trace pattern (smooth itself without traces)
  std::vector<double> traceDirections; ///< radians, in the image (x right, y down): traces crossing the window
  Vec2 offset;
  int reach = 0;
};

float traceAt(const cv::Mat& traces, int k, double x, double y);

BlobWindow makeWindow(const cv::Mat& image, const Vec2& c, int reach, const cv::Mat& traces = cv::Mat(),
                      const cv::Mat& orientations = cv::Mat(), int k = 1) {
  constexpr double sigma = 1.5;
  constexpr int pad = 6; // OpenCV's kernel radius for sigma 1.5 (13 taps)
  const cv::Rect all(0, 0, image.cols, image.rows);
  const cv::Rect roi = cv::Rect(int(c.x()) - reach, int(c.y()) - reach, 2 * reach + 1, 2 * reach + 1) & all;
  const cv::Rect padded = cv::Rect(roi.x - pad, roi.y - pad, roi.width + 2 * pad, roi.height + 2 * pad) & all;
  cv::Mat blurred;
  cv::GaussianBlur(image(padded), blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  BlobWindow w;
  w.smooth = blurred(cv::Rect(roi.x - padded.x, roi.y - padded.y, roi.width, roi.height));
  // The traces found at the level kt: the centroid reads the window without them (their
  // coarse estimate is enough for a start); the fit models them at full resolution along
  // their directions (traceBackground), taken from the orientations of the openings that
  // found them: the strongest, and a second one (a grid's, a loop's corner) holding at
  // least a quarter of the traces' weight, adjacent orientations merged.
  w.forCentroid = w.smooth;
  if (!traces.empty()) {
    const int n =
        orientations.empty() ? 0 : 1 + *std::max_element(orientations.begin<uchar>(), orientations.end<uchar>());
    std::vector<double> weight(std::max(n, 1), 0.0);
    double total = 0;
    const cv::Rect lv = cv::Rect(roi.x / k, roi.y / k, roi.width / k + 1, roi.height / k + 1) &
                        cv::Rect(0, 0, traces.cols, traces.rows);
    for (int y = lv.y; y < lv.y + lv.height; ++y)
      for (int x = lv.x; x < lv.x + lv.width; ++x) {
        const float t = traces.at<float>(y, x);
        if (t > 0) weight[orientations.at<uchar>(y, x)] += t, total += t;
      }
    if (total > 0) {
      w.forCentroid = w.smooth.clone();
      for (int y = 0; y < w.smooth.rows; ++y) {
        float* row = w.forCentroid.ptr<float>(y);
        for (int x = 0; x < w.smooth.cols; ++x) row[x] -= traceAt(traces, k, roi.x + x, roi.y + y);
      }
      for (int pass = 0; pass < 2 && n > 0; ++pass) {
        const int b = int(std::max_element(weight.begin(), weight.end()) - weight.begin());
        double mass = weight[b] + weight[(b + 1) % n] + weight[(b + n - 1) % n];
        if (pass == 1 && mass < 0.25 * total) break;
        w.traceDirections.push_back(M_PI * b / n);
        weight[b] = weight[(b + 1) % n] = weight[(b + n - 1) % n] = 0;
      }
    }
  }
  w.raw = image(roi);
  w.offset = Vec2(roi.x, roi.y);
  w.reach = reach;
  return w;
}

/// Room for the centroid's ring at up to 1.5 times the candidate's size, and for a dozen
/// background pixels on each side of the disc in every row and column.
int windowReach(double diameter, double priorDiameter) {
  return int(std::ceil(0.75 * std::max(diameter, priorDiameter) + 12));
}

/// Refinement of one candidate on its window. The profile-weighted centroid (refineBlob,
/// `start`, window coordinates) gives the start. Without a residual image, the anatomy is
/// then removed by the separable background about the current centre and the robust
/// sphere fit gives the answer (twice: the second background is carved about the first
/// fit's centre). `others`: neighbouring candidates (full-resolution centre, radius to
/// leave out).
bool fitCandidate(const BlobWindow& win, const Vec2& c, double diameter, const FiducialDetection& start,
                  double priorDiameter, const std::vector<std::pair<Vec2, double>>& others, FiducialDetection& out) {
  // The centroid may be pulled by pixels, its size estimate by more: start the fit from
  // it, at the candidate's size where the two disagree badly.
  double R = 0.5 * start.diameterPx;
  if (!(R > 0.35 * diameter && R < 0.65 * diameter)) R = 0.5 * diameter;
  if (priorDiameter > 0) R = 0.5 * priorDiameter;
  // Noise sigma of the smoothed window, from the raw window's second differences (a step
  // or a sphere's rim touches few of them; the median ignores those): var(d2) = 6 sigma^2
  // for white noise, and a Gaussian of sigma s divides sigma by 2 sqrt(pi) s.
  const cv::Mat& raw = win.raw;
  std::vector<float> d2(size_t(raw.rows / 2 + 1) * size_t(raw.cols / 2 + 1));
  size_t nd = 0;
  for (int y = 0; y < raw.rows; y += 2) {
    const float* r = raw.ptr<float>(y);
    for (int x = 1; x + 1 < raw.cols; x += 2) d2[nd++] = std::abs(r[x - 1] - 2 * r[x] + r[x + 1]);
  }
  if (nd == 0) return false;
  d2.resize(nd);
  std::nth_element(d2.begin(), d2.begin() + d2.size() / 2, d2.end());
  const double noise = 1.4826 * d2[d2.size() / 2] / std::sqrt(6.0) / (2 * std::sqrt(M_PI) * 1.5);
  std::vector<std::pair<Vec2, double>> near;
  for (const auto& [p, r] : others)
    if ((p - c).norm() > 0.25 * diameter && (p - c).norm() < win.reach + r + R) near.push_back({p - win.offset, r});
  const double circ = out.circularity;
  Vec2 centre = start.uv;
  std::vector<double> bgU, bgV;
  cv::Mat traceBg;
  std::vector<double> directions = win.traceDirections; // refined by the first background
  // The start may be off by a few pixels: carve generously first, then about the fit.
  for (double margin : {5.0, 3.0}) {
    if (directions.empty()) separableBackground(win.smooth, centre, R + margin, near, bgU, bgV);
    else traceBackground(win.smooth, centre, R + margin, near, directions, margin == 5.0, bgU, bgV, traceBg);
    if (!fitSphere(win.smooth, bgU, bgV, traceBg, centre, R, noise, 0.5 * priorDiameter, out)) return false;
    centre = out.uv;
    R = 0.5 * out.diameterPx;
  }
  out.circularity = circ;
  out.uv += win.offset;
  return true;
}

/// One blob candidate from the scale space: full-resolution centre, the diameter of the
/// scale that responded best, and that response in robust noise sigmas.
struct Candidate {
  Vec2 uv;
  double diameter, score;
  int level;   ///< index of the scale it was found at
  Vec2 coarse; ///< its pixel on that scale's level
};

/// Circularity (4 pi A / P^2) of the region around coarse pixel `p` of a smoothed feature
/// image that stays above half the value at `p`: a round blob's half-maximum contour is a
/// disc, an edge's or a ridge's is not.
double halfMaxCircularity(const cv::Mat& g, cv::Point p, double diameter) {
  const int reach = int(std::ceil(diameter)) + 2;
  const cv::Rect roi =
      cv::Rect(p.x - reach, p.y - reach, 2 * reach + 1, 2 * reach + 1) & cv::Rect(0, 0, g.cols, g.rows);
  const float peak = g.at<float>(p);
  if (!(peak > 0)) return 0;
  cv::Mat mask;
  cv::threshold(g(roi), mask, 0.5 * peak, 255, cv::THRESH_BINARY);
  mask.convertTo(mask, CV_8U);
  // Only within 0.7 diameters of the peak: a neighbouring sphere or a bone edge that
  // joins the region further out says nothing about this blob's shape.
  cv::Mat disc(mask.size(), CV_8U, cv::Scalar(0));
  cv::circle(disc, cv::Point(p.x - roi.x, p.y - roi.y), int(std::ceil(0.7 * diameter)), cv::Scalar(255), cv::FILLED);
  mask &= disc;
  cv::Mat labels;
  cv::connectedComponents(mask, labels, 8, CV_32S);
  const int own = labels.at<int>(p.y - roi.y, p.x - roi.x);
  if (own <= 0) return 0;
  mask = labels == own;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return 0;
  const auto& c = *std::max_element(contours.begin(), contours.end(),
                                    [](const auto& a, const auto& b) { return a.size() < b.size(); });
  // A few-pixel contour's polygon area misses half a pixel along the boundary.
  const double area = cv::contourArea(c) + 0.5 * cv::arcLength(c, true) / 2;
  const double perim = cv::arcLength(c, true);
  return perim > 0 ? std::min(1.0, 4 * M_PI * area / (perim * perim)) : 0;
}

/// The detection level: options.level, else the largest k in {1, 2, 4, 8} that keeps the
/// smallest expected blob >= 5 px across.
int detectionLevel(const FiducialDetectionOptions& o) {
  int k0 = o.level;
  if (k0 <= 0) {
    k0 = 1;
    for (int c : {2, 4, 8})
      if (o.minDiameterPx / c >= 5.0) k0 = c;
  }
  return k0;
}

/// Robust noise sigma of a level image, from its second differences along rows (a step or a
/// blob's rim touches few of them; the median ignores those): var(d2) = 6 sigma^2 for white
/// noise.
double levelNoise(const cv::Mat& level) {
  std::vector<float> d2;
  d2.reserve(size_t(level.rows / 3 + 1) * size_t(level.cols / 3 + 1));
  for (int y = 0; y < level.rows; y += 3) {
    const float* r = level.ptr<float>(y);
    for (int x = 1; x + 1 < level.cols; x += 3) d2.push_back(std::abs(r[x - 1] - 2 * r[x] + r[x + 1]));
  }
  if (d2.empty()) return 0;
  std::nth_element(d2.begin(), d2.begin() + d2.size() / 2, d2.end());
  return 1.4826 * d2[d2.size() / 2] / std::sqrt(6.0);
}

/// The trace pattern at level k (full-resolution pixel coordinates (x, y), bilinear between
/// the level's pixel centres: level pixel i covers full-resolution pixels k i .. k i + k - 1).
float traceAt(const cv::Mat& traces, int k, double x, double y) {
  const double cx = std::clamp((x - 0.5 * (k - 1)) / k, 0.0, traces.cols - 1.0);
  const double cy = std::clamp((y - 0.5 * (k - 1)) / k, 0.0, traces.rows - 1.0);
  const int x0 = std::min(int(cx), std::max(0, traces.cols - 2));
  const int y0 = std::min(int(cy), std::max(0, traces.rows - 2));
  const int x1 = std::min(x0 + 1, traces.cols - 1), y1 = std::min(y0 + 1, traces.rows - 1);
  const double fx = cx - x0, fy = cy - y0;
  const float* r0 = traces.ptr<float>(y0);
  const float* r1 = traces.ptr<float>(y1);
  return float((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]));
}

/// The feature image at level k0 and, for the raw image, the trace pattern found.
struct Feature {
  cv::Mat feature;
  /// Long thin structures (the FG's coil traces, wires) above the square opening's
  /// background, at level kt (empty: none, or a residual image): removed from the feature
  /// and from the candidates' full-resolution windows.
  cv::Mat traces;
  cv::Mat orientations; ///< CV_8U at level kt: the index of the opening that found each trace pixel
  int k0 = 1, kt = 1;
};

/// The trace pattern of `source` (Detection/TracePattern.h) at level kt, the level above
/// the detection's when its segments stay >= 8 px long there (the openings cost 8 times
/// less, and the traces, several pixels wide at the detection level, survive): the
/// line pattern (linePatternAbove: openings by segments of 1.3 d_max, longer than any
/// sphere's blob, above the square opening) of the level smoothed as the detection level
/// is (sigma 1 there, 0.5 on the level above: the two then subtract cleanly), where it
/// exceeds 4 of its noise sigmas, so that an image without traces keeps its background alone.
cv::Mat tracePattern(const cv::Mat& source, const FiducialDetectionOptions& o, int k0, int& kt, cv::Mat& orientations) {
  kt = o.traceLengthDiameters * o.maxDiameterPx / (2 * k0) >= 8 ? 2 * k0 : k0;
  const cv::Mat level = downsampleLevel(source, kt);
  constexpr double sigma = 0.5;
  cv::Mat smooth;
  cv::GaussianBlur(level, smooth, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  // The smoothing's noise gain: the root sum of squares of its 2D kernel (sum of the 1D
  // kernel's squares).
  const cv::Mat g = cv::getGaussianKernel(2 * int(std::ceil(4 * sigma)) + 1, sigma, CV_64F);
  const double gain = g.dot(g);
  const double tau = 4 * levelNoise(level) * gain;
  TracePatternOptions tp;
  tp.lengthPx = std::max(5.0, o.traceLengthDiameters * o.maxDiameterPx / kt);
  // Above the square opening at the same level (the spheres' own background, anatomy,
  // steps): what only a line explains; additive where traces cross.
  const int side = int(std::ceil(0.8 * o.maxDiameterPx / kt)) | 1;
  cv::Mat open;
  cv::morphologyEx(smooth, open, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)),
                   cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  return linePatternAbove(smooth, open, tau, tp, &orientations);
}

/// Feature image at level k0: the spheres above a background that keeps the anatomy's step
/// edges and the FG's traces. A grey opening with a square wider than any sphere's blob can
/// hold (side 0.8 d_max: a disc of diameter d holds no square wider than d / sqrt 2) removes
/// the spheres and keeps every broader structure, steps included: its top-hat leaves the
/// spheres, thin ridges and noise. A box mean instead leaves a vertebra's edge as a band of
/// the sphere's contrast. The thin ridges, the coil traces first, are the trace pattern
/// (tracePattern): where it is found it is background too, so a grid's crossings and a
/// trace through a sphere leave no blob. A light smoothing first keeps the openings (min
/// then max filters) from following the noise. The residual image has no background to
/// remove.
Feature featureImage(const cv::Mat& source, bool isResidual, const FiducialDetectionOptions& o, int k0, int threads) {
  Feature out;
  out.k0 = out.kt = k0;
  if (isResidual) {
    out.feature = downsampleLevel(source, k0);
    return out;
  }
  const cv::Mat coarse = downsampleLevel(source, k0);
  if (o.traceLengthDiameters > 0) {
    out.traces = tracePattern(source, o, k0, out.kt, out.orientations);
    if (cv::countNonZero(out.traces) == 0) out.traces.release(); // nothing line-like: the windows stay as they are
  }
  const int side = int(std::ceil(0.8 * o.maxDiameterPx / k0)) | 1;
  // In horizontal bands on the available cores. Each band is computed with a halo of
  // rows covering the smoothing's reach (4 rows: 9 taps at sigma 1) and the opening's two
  // passes' (side / 2 each), so its own rows are exactly the whole image's.
  const int rows = coarse.rows, cols = coarse.cols, halo = 4 + 2 * (side / 2) + 2;
  out.feature.create(rows, cols, CV_32F);
  const int bands = std::max(1, std::min(threads, rows / (4 * halo)));
  parallelFor(
      bands, bands,
      [&](long b0, long b1) {
        for (long b = b0; b < b1; ++b) {
          const int r0 = int(rows * b / bands), r1 = int(rows * (b + 1) / bands);
          const int h0 = std::max(0, r0 - halo), h1 = std::min(rows, r1 + halo);
          cv::Mat smooth, top;
          cv::GaussianBlur(coarse.rowRange(h0, h1), smooth, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REPLICATE);
          cv::morphologyEx(smooth, top, cv::MORPH_TOPHAT,
                           cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)), cv::Point(-1, -1), 1,
                           cv::BORDER_REPLICATE);
          cv::Mat own = top.rowRange(r0 - h0, r1 - h0);
          if (!out.traces.empty())
            for (int y = 0; y < own.rows; ++y) {
              float* row = own.ptr<float>(y);
              const double fy = k0 * (r0 + y) + 0.5 * (k0 - 1);
              for (int x = 0; x < cols; ++x)
                row[x] = std::max(0.0f, row[x] - traceAt(out.traces, out.kt, k0 * x + 0.5 * (k0 - 1), fy));
            }
          own.copyTo(out.feature.rowRange(r0, r1));
        }
      },
      1);
  return out;
}

/// One scale of the blob measure.
struct Scale {
  int k;
  double d, sigma, noise, maxScore; ///< diameter (full res), smoothing and LoG noise (level px)
  cv::Mat score;
  cv::Mat smoothed; ///< the smoothed feature image (for the candidates' circularity)
};

/// The blob measure -lambda_max (where both curvatures are negative) of the smoothed
/// image `g` and its Laplacian, both of g's size.
void blobMeasure(const cv::Mat& g, cv::Mat& score, cv::Mat& lap) {
  score = cv::Mat(g.size(), CV_32F, cv::Scalar(0));
  lap = cv::Mat(g.size(), CV_32F, cv::Scalar(0));
  // In lanes of four pixels (a scalar sqrt keeps the compiler from vectorising it). The
  // last group of a row overlaps the one before rather than reading past the row; a
  // level narrower than 6 pixels holds no blob of >= 5 px and scores nothing.
  const F4 two = F4::all(2), quarter = F4::all(0.25f), half = F4::all(0.5f), four = F4::all(4), zero = F4::all(0);
  const int last = g.cols - 2; // pixels 1 .. last have both neighbours
  for (int y = 1; y + 1 < g.rows && last >= 4; ++y) {
    const float* a = g.ptr<float>(y - 1);
    const float* b = g.ptr<float>(y);
    const float* c = g.ptr<float>(y + 1);
    float* s = score.ptr<float>(y);
    float* l = lap.ptr<float>(y);
    for (int x0 = 1; x0 <= last; x0 += F4::lanes) {
      const int x = std::min(x0, last - (F4::lanes - 1));
      const F4 b0 = F4::load(b + x);
      const F4 dxx = F4::load(b + x - 1) - two * b0 + F4::load(b + x + 1);
      const F4 dyy = F4::load(a + x) - two * b0 + F4::load(c + x);
      const F4 dxy = quarter * (F4::load(c + x + 1) - F4::load(c + x - 1) - F4::load(a + x + 1) + F4::load(a + x - 1));
      const F4 lmax = half * (dxx + dyy + sqrt((dxx - dyy) * (dxx - dyy) + four * dxy * dxy));
      max(zero - lmax, zero).store(s + x); // -lambda_max where both curvatures are negative
      (dxx + dyy).store(l + x);
    }
  }
}

/// Scale space of a blob measure: at scales matched to diameters from d_min to d_max
/// (steps of at most 40%: the response of a blob falls little across one), the Hessian of
/// the Gaussian-smoothed feature image; the score is the weaker of the two curvatures
/// (-lambda_max, both must be negative), so a straight edge or a ridge, curved across but
/// not along, scores nothing however strong it is. Each scale is computed on the coarsest
/// level that keeps its blob >= 5 px across (the smoothing there is a few pixels wide:
/// cheap), with the robust sigma of its own Laplacian's noise, which makes scales and
/// images comparable.
std::vector<Scale> blobScales(const cv::Mat& feature, const FiducialDetectionOptions& o, int k0, int threads) {
  const int nScales = o.maxDiameterPx > 1.05 * o.minDiameterPx
                          ? 1 + int(std::ceil(std::log(o.maxDiameterPx / o.minDiameterPx) / std::log(1.4)))
                          : 1;
  std::vector<std::pair<int, cv::Mat>> levels{{k0, feature}};
  auto featureAt = [&](int k) -> const cv::Mat& {
    while (levels.back().first < k)
      levels.push_back({2 * levels.back().first, downsampleLevel(levels.back().second, 2)});
    for (const auto& l : levels)
      if (l.first == k) return l.second;
    return levels.back().second;
  };
  // Each scale's level first (the levels are shared), then the scales on the available
  // cores: they are independent.
  std::vector<Scale> scales(nScales);
  std::vector<const cv::Mat*> scaleFeature(nScales);
  for (int j = 0; j < nScales; ++j) {
    const double d = nScales == 1
                         ? o.minDiameterPx
                         : o.minDiameterPx * std::pow(o.maxDiameterPx / o.minDiameterPx, double(j) / (nScales - 1));
    int k = k0;
    while (2 * k <= 8 * k0 && d / (2 * k) >= 5.0 && 2 * k <= 16) k *= 2;
    featureAt(k);
    scales[j].k = k;
    scales[j].d = d;
  }
  for (int j = 0; j < nScales; ++j) scaleFeature[j] = &featureAt(scales[j].k); // levels no longer grow
  parallelFor(
      nScales, std::min(threads, nScales),
      [&](long jb, long je) {
        for (long j = jb; j < je; ++j) {
          const int k = scales[j].k;
          const double d = scales[j].d;
          const double dk = d / k, sigma = 0.3 * dk;
          cv::Mat g, score, lap;
          cv::GaussianBlur(*scaleFeature[j], g, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
          blobMeasure(g, score, lap);
          double med, sig, maxScore;
          robustStats(lap, med, sig, g.total() > 100000 ? 4 : 2);
          cv::minMaxLoc(score, nullptr, &maxScore);
          scales[j] = {k, d, sigma, sig, maxScore, score, g};
        }
      },
      1);
  return scales;
}

/// The candidates: local maxima of each scale's score above its threshold, in noise sigmas
/// of that scale; across scales one blob responds at several, so only the strongest within
/// half a diameter is kept, at most options.maxCandidates, strongest first.
std::vector<Candidate> blobCandidates(const std::vector<Scale>& scales, const FiducialDetectionOptions& o) {
  // The strongest scale-normalised response (sigma^2 |lambda|, comparable across scales)
  // bounds the thresholds from below: a noiseless image has no sigma to go by, and a
  // twentieth of the strongest blob is no blob.
  double strongest = 0;
  for (const Scale& sc : scales) strongest = std::max(strongest, sc.sigma * sc.sigma * sc.maxScore);
  std::vector<Candidate> candidates;
  for (size_t j = 0; j < scales.size(); ++j) {
    const Scale& sc = scales[j];
    const int k = sc.k;
    const double floor = strongest / (sc.sigma * sc.sigma);
    const double norm = std::max(sc.noise, 1e-3 * floor);
    const double threshold = std::max(o.thresholdSigma * sc.noise, 0.05 * floor);
    if (!(threshold > 0)) continue;
    const cv::Mat& score = sc.score;
    for (int y = 1; y + 1 < score.rows; ++y) {
      const float* s0 = score.ptr<float>(y - 1);
      const float* s1 = score.ptr<float>(y);
      const float* s2 = score.ptr<float>(y + 1);
      for (int x = 1; x + 1 < score.cols; ++x) {
        const float v = s1[x];
        if (v <= threshold) continue;
        // Local maximum (ties broken toward the first pixel in scan order).
        if (!(v > s0[x - 1] && v > s0[x] && v > s0[x + 1] && v > s1[x - 1] && v >= s1[x + 1] && v >= s2[x - 1] &&
              v >= s2[x] && v >= s2[x + 1]))
          continue;
        // Coarse pixel (x, y) covers full-resolution pixels k x .. k x + k - 1: centre k x + (k-1)/2.
        candidates.push_back({Vec2(k * x + (k - 1) / 2.0, k * y + (k - 1) / 2.0), sc.d, v / norm, int(j), Vec2(x, y)});
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  std::vector<Candidate> kept;
  for (const Candidate& c : candidates) {
    bool taken = false;
    for (const Candidate& k : kept)
      if ((c.uv - k.uv).norm() < 0.4 * std::max(c.diameter, k.diameter)) taken = true;
    if (!taken) kept.push_back(c);
    if (static_cast<int>(kept.size()) >= o.maxCandidates) break;
  }
  return kept;
}

/// Refinement of the candidates on the full-resolution image (the residual's when
/// `isResidual`), lightly smoothed (a symmetric kernel moves no centroid) so that noise
/// neither jitters the centroid nor biases the size; only the windows around candidates
/// are needed. Every sphere has the same size and the two layers' blobs differ by only
/// ~10%: the fits tie their radius to the median of the candidates' (a sphere beside a
/// bright band otherwise grows into the band and moves by pixels). Returns the fitted
/// detections that pass the circularity, size and elongation gates, one per blob.
std::vector<FiducialDetection> refineCandidates(const cv::Mat& source, bool isResidual, const Feature& feature,
                                                const std::vector<Candidate>& kept, const std::vector<Scale>& scales,
                                                const FiducialDetectionOptions& o, int threads) {
  std::vector<std::pair<Vec2, double>> others; // every candidate, to be left out of its neighbours' backgrounds
  for (const Candidate& c : kept) others.push_back({c.uv, 0.6 * c.diameter + 3});
  // Circularity first: it is cheap and rejects edges' and ridges' responses.
  std::vector<const Candidate*> round;
  std::vector<double> circularity;
  for (const Candidate& c : kept) {
    const Scale& sc = scales[c.level];
    const double circ =
        halfMaxCircularity(sc.smoothed, cv::Point(int(c.coarse.x()), int(c.coarse.y())), c.diameter / sc.k);
    if (circ < o.minCircularity) continue;
    round.push_back(&c);
    circularity.push_back(circ);
  }
  // Each round candidate's window and centroid, then (raw image) its robust fit: every
  // candidate on its own, so on the available cores (results do not depend on the split).
  struct Work {
    BlobWindow win;
    FiducialDetection start, det;
    bool started = false, fitted = false;
  };
  std::vector<Work> work(round.size());
  const long nRound = static_cast<long>(round.size());
  const int fitThreads = std::max(1, std::min(threads, int(nRound / 4)));
  parallelFor(nRound, fitThreads, [&](long b, long e) {
    for (long i = b; i < e; ++i) {
      const Candidate& c = *round[i];
      Work& w = work[i];
      w.win = makeWindow(source, c.uv, windowReach(c.diameter, 0.0), feature.traces, feature.orientations, feature.kt);
      w.started = refineBlob(w.win.forCentroid, c.uv - w.win.offset, c.diameter, w.start);
    }
  });
  // The prior diameter for the fits: the median of the candidates' centroid sizes (the
  // spheres outnumber whatever else passes; a size pulled by the anatomy does not move a
  // median), for the raw image only.
  double priorDiameter = 0;
  if (!isResidual && round.size() >= 5) {
    std::vector<double> d;
    for (const Work& w : work)
      if (w.started && w.start.diameterPx >= 0.75 * o.minDiameterPx && w.start.diameterPx <= 1.25 * o.maxDiameterPx)
        d.push_back(w.start.diameterPx);
    if (d.size() >= 5) {
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      priorDiameter = d[d.size() / 2];
    }
  }
  parallelFor(nRound, fitThreads, [&](long b, long e) {
    for (long i = b; i < e; ++i) {
      const Candidate& c = *round[i];
      Work& w = work[i];
      w.det.circularity = circularity[i];
      if (isResidual) {
        // The residual image has no background: the centroid is the answer.
        if (!w.started) continue;
        const double circ = w.det.circularity;
        w.det = w.start;
        w.det.circularity = circ;
        w.det.uv += w.win.offset;
        w.fitted = true;
        continue;
      }
      const int reach = windowReach(c.diameter, priorDiameter);
      if (reach != w.win.reach) {
        // The fit's window is sized from the prior diameter; the centroid's pixels are the
        // same in either window (the smoothing reads beyond it).
        const Vec2 old = w.win.offset;
        w.win = makeWindow(source, c.uv, reach, feature.traces, feature.orientations, feature.kt);
        if (w.started) w.start.uv += old - w.win.offset;
        else w.started = refineBlob(w.win.forCentroid, c.uv - w.win.offset, c.diameter, w.start);
      }
      if (w.started) w.fitted = fitCandidate(w.win, c.uv, c.diameter, w.start, priorDiameter, others, w.det);
    }
  });
  std::vector<FiducialDetection> out;
  for (size_t n = 0; n < round.size(); ++n) {
    if (!work[n].fitted) continue;
    const FiducialDetection& det = work[n].det;
    if (det.diameterPx < 0.75 * o.minDiameterPx || det.diameterPx > 1.25 * o.maxDiameterPx) continue;
    if (det.elongation > o.maxElongation) continue; // a merged pair
    // Two candidates of one blob (an elongated response) refine onto one centre.
    bool duplicate = false;
    for (const auto& e : out)
      if ((e.uv - det.uv).norm() < 0.25 * (e.diameterPx + det.diameterPx)) duplicate = true;
    if (!duplicate) out.push_back(det);
  }
  return out;
}

/// A sphere's peak contrast in the line-integral domain, where the anatomy only adds, is
/// its material's mu times its diameter, whatever lies behind it: the same for all the
/// spheres of one material and size. Anatomy and noise that pass the shape gates are
/// fainter: keep the detections whose fitted peak (strength / d^2) reaches 55% of the
/// reference, the 80th percentile (the spheres are most of the strongest detections even
/// when spurious blobs outnumber them), divided by the frame's spread of expected peaks
/// (options.peakSpread: mixed materials or sizes). Fewer than 5 detections are kept as
/// they are.
std::vector<FiducialDetection> keepStrongPeaks(const std::vector<FiducialDetection>& out, double spread) {
  if (out.size() < 5) return out;
  std::vector<double> peak;
  for (const auto& e : out) peak.push_back(e.strength / (e.diameterPx * e.diameterPx));
  std::vector<double> sorted = peak;
  const size_t q = std::min(sorted.size() - 1, size_t(0.8 * sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + q, sorted.end());
  const double ref = sorted[q] / std::max(1.0, spread);
  std::vector<FiducialDetection> strong;
  for (size_t i = 0; i < out.size(); ++i)
    if (peak[i] >= 0.55 * ref) strong.push_back(out[i]);
  return strong;
}

/// Two detections that refined onto clearly overlapping discs (centres closer than 0.8
/// diameters) are one merged blob: drop both. Touching spheres are kept: each fit leaves
/// its neighbours' discs out of its background and barely reaches into them.
std::vector<FiducialDetection> dropOverlappingPairs(const std::vector<FiducialDetection>& out) {
  std::vector<char> drop(out.size(), 0);
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t j = i + 1; j < out.size(); ++j)
      if ((out[i].uv - out[j].uv).norm() < 0.4 * (out[i].diameterPx + out[j].diameterPx)) drop[i] = drop[j] = 1;
  std::vector<FiducialDetection> result;
  for (size_t i = 0; i < out.size(); ++i)
    if (!drop[i]) result.push_back(out[i]);
  return result;
}

} // namespace

std::vector<FiducialDetection> detectFiducials(const cv::Mat& L, const FiducialDetectionOptions& o,
                                               const cv::Mat& residual) {
  if (L.empty() || L.type() != CV_32FC1) throw InputError("fiducial detection: expected a CV_32F line-integral image");
  if (!residual.empty() && (residual.size() != L.size() || residual.type() != CV_32FC1))
    throw InputError("fiducial detection: the residual image must be CV_32F of the image's size");
  if (!(o.minDiameterPx > 0) || !(o.maxDiameterPx >= o.minDiameterPx))
    throw InputError("fiducial detection: expected diameters must satisfy 0 < min <= max");
  const bool isResidual = !residual.empty();
  const cv::Mat source = isResidual ? residual : L;
  const int threads = o.threads > 0 ? o.threads : defaultThreadCount();
  const int k0 = detectionLevel(o);

  const Feature feature = featureImage(source, isResidual, o, k0, threads);
  const std::vector<Scale> scales = blobScales(feature.feature, o, k0, threads);
  const std::vector<Candidate> candidates = blobCandidates(scales, o);
  std::vector<FiducialDetection> out = refineCandidates(source, isResidual, feature, candidates, scales, o, threads);
  if (!isResidual) out = keepStrongPeaks(out, o.peakSpread);
  return dropOverlappingPairs(out);
}

} // namespace mtfn

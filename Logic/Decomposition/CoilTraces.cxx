#include "Decomposition/CoilTraces.h"

#include "Core/Parallel.h"
#include "Geometry/ImageLevels.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace mtfn {
namespace {

constexpr int kThetaBins = 360; // 0.5 degree

double robustSigma(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  const float med = *mid;
  for (float& x : v) x = std::abs(x - med);
  std::nth_element(v.begin(), mid, v.end());
  return 1.4826 * *mid;
}

/// A line x cos(theta) + y sin(theta) = rho (full-resolution px).
struct Line {
  double theta = 0, rho = 0;
  Vec2 normal() const { return {std::cos(theta), std::sin(theta)}; }
  Vec2 along() const { return {-std::sin(theta), std::cos(theta)}; }
};

/// The band |d| <= half around a line sampled on an (s, d) grid: s in 1 px steps over the
/// part of the line inside the image, d in `step` px. NaN where no value.
struct Band {
  double s0 = 0; ///< s of row 0
  int rows = 0, cols = 0;
  double half = 0, step = 0.5;
  int rowStep = 1;      ///< px of s per row
  std::vector<float> v; ///< rows x cols
  double s(double r) const { return s0 + r * rowStep; }
  float at(int r, int c) const { return v[size_t(r) * cols + c]; }
  double d(int c) const { return -half + c * step; }
};

Band sampleBand(const cv::Mat& L, const cv::Mat& ignore, const Line& line, double half, int rowStep = 1,
                double step = 0.5, double sLo = -1e9, double sHi = 1e9) {
  Band b;
  b.half = half;
  b.step = step;
  b.rowStep = rowStep;
  b.cols = int(std::round(2 * half / b.step)) + 1;
  const Vec2 n = line.normal(), e = line.along(), p0 = line.rho * n;
  // s range: the part of the line within the image (clip against the four borders).
  double lo = -1e9, hi = 1e9;
  auto clip = [&](double p, double dir, double maxv) {
    if (std::abs(dir) < 1e-12) {
      if (p < 0 || p > maxv) lo = 1, hi = 0;
      return;
    }
    double a = (0 - p) / dir, c = (maxv - p) / dir;
    if (a > c) std::swap(a, c);
    lo = std::max(lo, a);
    hi = std::min(hi, c);
  };
  clip(p0.x(), e.x(), L.cols - 1);
  clip(p0.y(), e.y(), L.rows - 1);
  lo = std::max(lo, sLo); // only the part asked for
  hi = std::min(hi, sHi);
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || hi - lo > 4.0 * (L.cols + L.rows)) return b;
  b.s0 = std::ceil(lo);
  b.rows = int((std::floor(hi) - b.s0) / rowStep) + 1;
  b.v.assign(size_t(b.rows) * b.cols, std::numeric_limits<float>::quiet_NaN());
  // sample() inlined by hand with the image's pointers hoisted (this loop runs over every
  // candidate line's band: most of the search's time).
  const bool useIgnore = !ignore.empty();
  const uchar* ig = useIgnore ? ignore.data : nullptr;
  const size_t igStep = useIgnore ? ignore.step[0] : 0;
  const uchar* base = L.data;
  const size_t step0 = L.step[0];
  const int maxX = L.cols - 1, maxY = L.rows - 1;
  const double nx = n.x(), ny = n.y();
  for (int r = 0; r < b.rows; ++r) {
    const Vec2 c = p0 + b.s(r) * e;
    float* out = &b.v[size_t(r) * b.cols];
    for (int k = 0; k < b.cols; ++k) {
      const double d = b.d(k), x = c.x() + d * nx, y = c.y() + d * ny;
      if (!(x >= 0 && y >= 0)) continue;  // (NaN too)
      const int x0 = int(x), y0 = int(y); // floor for x, y >= 0
      if (x0 >= maxX || y0 >= maxY) continue;
      if (useIgnore && (ig[size_t(y0) * igStep + x0] || ig[size_t(y0 + 1) * igStep + x0 + 1])) continue;
      const float fx = float(x - x0), fy = float(y - y0);
      const float* r0 = reinterpret_cast<const float*>(base + size_t(y0) * step0) + x0;
      const float* r1 = reinterpret_cast<const float*>(base + size_t(y0 + 1) * step0) + x0;
      out[k] = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    }
  }
  return b;
}

/// Per chunk of rows: the background a + b d fitted outside the trace (|d| > w), removed,
/// and the mean remaining profile; its noise from the background pixels' scatter.
struct Chunk {
  int r0 = 0, r1 = 0;    ///< rows [r0, r1)
  std::vector<double> q; ///< mean profile above the background (cols)
  std::vector<int> count;
  double amplitude = 0, sigma = 1e30, offset = 0; ///< template amplitude and its sigma; centroid offset (px)
};

Chunk measureChunk(const Band& b, int r0, int r1, double w, const std::vector<double>& templ) {
  // The background pixels' scratch, one per thread (this runs for every chunk of every
  // candidate line: an allocation each time cost as much as the chunk's sums).
  thread_local std::vector<float> outer;
  Chunk ch;
  ch.r0 = r0;
  ch.r1 = r1;
  ch.q.assign(b.cols, 0.0);
  ch.count.assign(b.cols, 0);
  // Least squares a + b d over the outer pixels.
  double S = 0, Sd = 0, Sdd = 0, Sv = 0, Svd = 0;
  for (int r = r0; r < r1; ++r)
    for (int c = 0; c < b.cols; ++c) {
      const float v = b.at(r, c);
      const double d = b.d(c);
      if (std::isnan(v) || std::abs(d) <= w) continue;
      S += 1, Sd += d, Sdd += d * d, Sv += v, Svd += v * d;
    }
  const double det = S * Sdd - Sd * Sd;
  if (S < 10 || !(det > 0)) return ch;
  const double bb = (S * Svd - Sd * Sv) / det, aa = (Sv - bb * Sd) / S;
  outer.clear();
  for (int r = r0; r < r1; ++r)
    for (int c = 0; c < b.cols; ++c) {
      const float v = b.at(r, c);
      if (std::isnan(v)) continue;
      const double d = b.d(c), e = v - (aa + bb * d);
      ch.q[c] += e;
      ++ch.count[c];
      if (std::abs(d) > w) outer.push_back(float(e));
    }
  for (int c = 0; c < b.cols; ++c) ch.q[c] = ch.count[c] ? ch.q[c] / ch.count[c] : 0.0;
  // One pixel's noise, over the number of independent pixels per d sample (rows x d
  // samples per px, the 0.5 px grid samples each pixel twice).
  const double pix = robustSigma(outer);
  double tt = 0, tq = 0;
  int nUsed = 0;
  for (int c = 0; c < b.cols; ++c) {
    if (!ch.count[c]) continue;
    tt += templ[c] * templ[c];
    tq += templ[c] * ch.q[c];
    nUsed = std::max(nUsed, ch.count[c]);
  }
  if (!(tt > 0) || nUsed == 0) return ch;
  ch.amplitude = tq / tt;
  // Var(sum t q / sum t^2) = pix^2 / n_rows * (sum t^2 over px) / (sum t^2)^2, 2 samples per px.
  ch.sigma = pix / std::sqrt(double(nUsed)) / std::sqrt(tt * b.step);
  ch.sigma = std::max(ch.sigma, 1e-3 * std::abs(ch.amplitude) + 1e-12); // a noiseless image
  double m = 0, mw = 0;
  for (int c = 0; c < b.cols; ++c) {
    const double d = b.d(c);
    if (std::abs(d) > w || !ch.count[c]) continue;
    const double q = std::max(0.0, ch.q[c]);
    m += q * d;
    mw += q;
  }
  ch.offset = mw > 0 ? m / mw : 0.0;
  return ch;
}

/// What a line must show to be a trace, in the pixels of the image it is followed on.
struct FollowParams {
  double w = 4, minLength = 80, snrMin = 6;
  double pad = 4;    ///< the band reaches 1.5 w + pad beyond the centre line
  double step = 0.5; ///< the band's sampling across the line (px)
  int chunkLen = 24, sub = 6;
  /// The gates' tolerances (the defaults are the full-resolution ones; a prefilter on a
  /// coarser level loosens them so that it never refuses what the full resolution takes).
  double oddMax = 0.25, sideMax = 1.0, kinkMin = 0.3, wideMax = 0.5;
};

/// Follow one candidate line on `L`: chunks of rows along it, the stretches where the
/// trace's template stands out, their averaged profile, centre and direction refined
/// (twice); the stretch found, or none when a gate refuses it. `traces` (optional): the
/// stretches already taken, which a duplicate of is refused.
std::optional<CoilTrace> followLine(const cv::Mat& L, const cv::Mat& ignore, Line line, const FollowParams& prm,
                                    const std::vector<CoilTrace>* traces, double sLo = -1e9, double sHi = 1e9) {
  const double w = prm.w;
  const double half = 1.5 * w + prm.pad, tplSigma = std::max(0.5, w / 2.5);
  const int chunkLen = prm.chunkLen;
  for (int pass = 0; pass < 3; ++pass) {
    const int rs = 1, cl = chunkLen;
    Band band = sampleBand(L, ignore, line, half, rs, prm.step, sLo, sHi);
    if (band.rows < cl) return std::nullopt;
    std::vector<double> templ(band.cols);
    for (int c = 0; c < band.cols; ++c) templ[c] = std::exp(-0.5 * std::pow(band.d(c) / tplSigma, 2));
    std::vector<Chunk> chunks;
    for (int r = 0; r + cl / 2 <= band.rows; r += cl)
      chunks.push_back(measureChunk(band, r, std::min(band.rows, r + cl), w, templ));
    // Runs of chunks whose mean with their two neighbours stands 2.5 sigma out (behind the
    // patient one chunk of a faint trace may not), bridging one weak chunk; the chunks
    // that stand out alone (1) steer the centre line, the others (2) only extend the run.
    std::vector<char> on(chunks.size());
    for (size_t i = 0; i < chunks.size(); ++i) {
      double a3 = 0, v3 = 0;
      int n3 = 0;
      for (size_t j = i == 0 ? 0 : i - 1; j <= std::min(chunks.size() - 1, i + 1); ++j, ++n3)
        a3 += chunks[j].amplitude, v3 += std::pow(std::min(chunks[j].sigma, 1e3), 2);
      const bool alone = chunks[i].amplitude > 2.5 * chunks[i].sigma;
      on[i] = alone ? 1 : (a3 / n3 > 2.5 * std::sqrt(v3) / n3 && chunks[i].amplitude > 0) ? 2 : 0;
    }
    for (size_t i = 1; i + 1 < chunks.size(); ++i)
      if (!on[i] && on[i - 1] && on[i + 1]) on[i] = 2;
    // The longest run (others on the same line are found as their own peaks' lines).
    size_t bestA = 0, bestB = 0;
    for (size_t i = 0; i < chunks.size();) {
      if (!on[i]) {
        ++i;
        continue;
      }
      size_t j = i;
      while (j < chunks.size() && on[j]) ++j;
      if (j - i > bestB - bestA) bestA = i, bestB = j;
      i = j;
    }
    // A run ends where a chunk stands out alone: the neighbours' mean only bridges.
    while (bestB > bestA && on[bestA] == 2) ++bestA;
    while (bestB > bestA && on[bestB - 1] == 2) --bestB;
    if (bestB == bestA) return std::nullopt;
    const double len = double(chunks[bestB - 1].r1 - chunks[bestA].r0) * rs;
    if (len < prm.minLength) return std::nullopt;
    // Refine: the chunks' centroid offsets against s, a straight line through them.
    double S = 0, Ss = 0, Sss = 0, So = 0, Sso = 0;
    for (size_t i = bestA; i < bestB; ++i) {
      const Chunk& ch = chunks[i];
      if (on[i] != 1) continue;
      const double s = band.s(0.5 * (ch.r0 + ch.r1)), wt = std::pow(ch.amplitude / ch.sigma, 2);
      S += wt, Ss += wt * s, Sss += wt * s * s, So += wt * ch.offset, Sso += wt * s * ch.offset;
    }
    const double det = S * Sss - Ss * Ss;
    double slope = 0, icpt = S > 0 ? So / S : 0.0;
    if (det > 1e-9 * S * S) slope = (S * Sso - Ss * So) / det, icpt = (So - slope * Ss) / S;
    if (pass < 2) {
      // Offset d = icpt + slope s: rotate by -atan(slope) and shift.
      const Vec2 n = line.normal(), e = line.along();
      const Vec2 p = line.rho * n + icpt * n, dir = (e + slope * n).normalized();
      Line next;
      next.theta = std::atan2(dir.x(), -dir.y()); // normal = (dir.y, -dir.x) rotated: n = (cos, sin)
      Vec2 nn(std::cos(next.theta), std::sin(next.theta));
      if (nn.dot(n) < 0) next.theta += M_PI, nn = -nn;
      next.rho = nn.dot(p);
      if (!std::isfinite(next.theta) || !std::isfinite(next.rho)) return std::nullopt;
      line = next;
      continue;
    }
    // Final pass: the stretch's profile over all its chunks, its noise, the gates.
    CoilTrace tr;
    tr.profileStepPx = band.step;
    std::vector<double> q(band.cols, 0.0);
    std::vector<double> amps;
    double sumW = 0;
    for (size_t i = bestA; i < bestB; ++i) {
      const Chunk& ch = chunks[i];
      const double n = ch.r1 - ch.r0;
      for (int c = 0; c < band.cols; ++c) q[c] += n * ch.q[c];
      sumW += n;
      amps.push_back(ch.amplitude);
    }
    for (double& v : q) v /= sumW;
    // The profile's noise: the chunks' amplitude scatter over sqrt(count), or their own
    // sigmas when the scatter is smaller (few chunks).
    double ampMean = std::accumulate(amps.begin(), amps.end(), 0.0) / amps.size(), var = 0, sig2 = 0;
    for (size_t i = bestA; i < bestB; ++i) {
      var += std::pow(chunks[i].amplitude - ampMean, 2);
      sig2 += std::pow(std::min(chunks[i].sigma, 1e3), 2);
    }
    const double nC = double(amps.size());
    const double ampSigma = std::sqrt(std::max(var / std::max(1.0, nC - 1), sig2 / nC) / nC);
    // Symmetric about the centre: an anatomy's step edge leaves an odd profile.
    double even = 0, odd = 0, peak = 0;
    const int mid = band.cols / 2;
    for (int c = 0; c <= mid; ++c) {
      const int m = band.cols - 1 - c;
      if (std::abs(band.d(c)) > w) continue;
      even += std::pow(0.5 * (q[c] + q[m]), 2);
      odd += std::pow(0.5 * (q[c] - q[m]), 2);
      peak = std::max(peak, 0.5 * (q[c] + q[m]));
    }
    tr.snr = ampMean / ampSigma;
    if (!(tr.snr >= prm.snrMin) || !(odd < prm.oddMax * even) || !(peak > 0)) return std::nullopt;
    // A trace returns to one background on both sides; a step edge (a vertebra's, a
    // plate's) leaves two levels: lines fitted to each side's outer profile, met at d = 0.
    // Likewise a kink (a plate's edge seen obliquely: a ramp meeting a flat) leaves two
    // slopes: the sides' lines must agree in slope as well.
    auto sideLine = [&](double sign, double& slope) {
      double S0 = 0, S1 = 0, S2 = 0, T0 = 0, T1 = 0;
      for (int c = 0; c < band.cols; ++c) {
        const double d = band.d(c);
        if (d * sign <= w) continue;
        S0 += 1, S1 += d, S2 += d * d, T0 += q[c], T1 += q[c] * d;
      }
      const double det = S0 * S2 - S1 * S1;
      slope = det > 0 ? (S0 * T1 - S1 * T0) / det : 0.0;
      return det > 0 ? (T0 * S2 - T1 * S1) / det : 0.0;
    };
    double slopeR, slopeL;
    const double atR = sideLine(1, slopeR), atL = sideLine(-1, slopeL);
    // (The anatomy beside a faint trace tilts the sides by a good part of its peak; a
    // kink tilts both away from the centre.)
    const bool kink = slopeR * w < -prm.kinkMin * peak && slopeL * w > prm.kinkMin * peak;
    if (!(std::abs(atR - atL) < prm.sideMax * peak) || kink) return std::nullopt;
    // The ends at a finer step, sub-chunks of 6 rows (the chunks' 24 are too coarse for a
    // loop's corner).
    const int sub = prm.sub;
    auto subAmp = [&](int r0) {
      if (r0 < 0 || r0 + sub > band.rows) return -1e30;
      return measureChunk(band, r0, r0 + sub, w, templ).amplitude;
    };
    int first = chunks[bestA].r0, last = chunks[bestB - 1].r1; // rows [first, last)
    // The reference: the median chunk (an end chunk may be half off the trace).
    std::vector<double> sortedAmps = amps;
    std::nth_element(sortedAmps.begin(), sortedAmps.begin() + sortedAmps.size() / 2, sortedAmps.end());
    const double half = 0.5 * sortedAmps[sortedAmps.size() / 2];
    // Each end where the sum of (sub-chunk amplitude - threshold) from a point well
    // inside the run is largest: a change point, robust to one noisy sub-chunk either way.
    {
      const int in0 = std::min(first + 2 * chunkLen, (first + last) / 2) / sub * sub;
      const int in1 = std::max(last - 2 * chunkLen, (first + last) / 2) / sub * sub;
      double acc = 0, best = 0;
      int arg = in0;
      for (int r = in0 - sub; r >= first - chunkLen; r -= sub) {
        const double am = subAmp(r);
        if (am < -1e29) break;
        acc += am - half;
        if (acc > best) best = acc, arg = r;
      }
      const int newFirst = arg;
      acc = best = 0;
      arg = in1;
      for (int r = in1; r + sub <= last + chunkLen; r += sub) {
        const double am = subAmp(r);
        if (am < -1e29) break;
        acc += am - half;
        if (acc > best) best = acc, arg = r + sub;
      }
      first = newFirst;
      last = arg;
    }
    if (last - first < prm.minLength) return std::nullopt;
    // Wider around, the background must still be one line: four levels beside the trace
    // (near and far on each side, averaged over the stretch) collinear to within half the
    // trace's peak. A plate's edge seen obliquely is a ramp wider than the band, which
    // the test above cannot see; a trace on a sloped anatomy passes.
    {
      const double wide = 6 * w + 1.5 * prm.pad;
      // (Over the stretch's rows only, at 1 px across: levels are means.)
      const Band wb = sampleBand(L, ignore, line, wide, 1, 1.0, band.s(std::max(0, first)), band.s(last - 1));
      const int shift = int(std::lround(wb.s0 - band.s0)); // wb's row 0 is band's row `shift`
      double lv[4] = {0, 0, 0, 0}, ld[4] = {0, 0, 0, 0};
      int ln[4] = {0, 0, 0, 0};
      for (int r = std::max(0, first) - shift; r < std::min(last - shift, wb.rows); ++r)
        for (int c = 0; c < wb.cols; ++c) {
          const float v = wb.at(r, c);
          const double d = wb.d(c);
          if (std::isnan(v)) continue;
          const double ad = std::abs(d);
          const int side = d < 0 ? 0 : 2;
          int k = -1;
          if (ad >= 3 * w) k = side == 0 ? 0 : 3;
          else if (ad >= 1.5 * w) k = side == 0 ? 1 : 2;
          if (k < 0) continue;
          lv[k] += v, ld[k] += d, ++ln[k];
        }
      // Near the image's edge a far level may be missing: three suffice; fewer, no
      // background to judge by, and the stretch is left alone.
      int levels = 0;
      double S0 = 0, S1 = 0, S2 = 0, T0 = 0, T1 = 0;
      for (int k = 0; k < 4; ++k) {
        if (ln[k] < 5 * (last - first) / 4) { // (half the 0.5 px grid's count)
          ln[k] = 0;
          continue;
        }
        lv[k] /= ln[k], ld[k] /= ln[k];
        S0 += 1, S1 += ld[k], S2 += ld[k] * ld[k], T0 += lv[k], T1 += lv[k] * ld[k];
        ++levels;
      }
      if (levels < 3) return std::nullopt;
      const double det = S0 * S2 - S1 * S1, slope = (S0 * T1 - S1 * T0) / det, icpt = (T0 - slope * S1) / S0;
      double worstDev = 0;
      for (int k = 0; k < 4; ++k)
        if (ln[k]) worstDev = std::max(worstDev, std::abs(lv[k] - (icpt + slope * ld[k])));
      if (!(worstDev < prm.wideMax * peak)) return std::nullopt;
    }
    // Already taken: a stretch on (nearly) the same line overlapping this one by half.
    const Vec2 nn = line.normal(), ee = line.along();
    const Vec2 A = line.rho * nn + (band.s0 + first) * ee, B = line.rho * nn + (band.s0 + last - 1) * ee;
    bool duplicate = false;
    static const std::vector<CoilTrace> none;
    for (const CoilTrace& t : traces ? *traces : none) {
      const Vec2 te = (t.b - t.a).normalized();
      if (std::abs(te.dot(ee)) < std::cos(3 * M_PI / 180)) continue;
      const Vec2 tn(te.y(), -te.x());
      if (std::abs((A - t.a).dot(tn)) > w || std::abs((B - t.a).dot(tn)) > w) continue;
      double s0 = (A - t.a).dot(te), s1 = (B - t.a).dot(te);
      if (s0 > s1) std::swap(s0, s1);
      const double overlap = std::min(s1, (t.b - t.a).norm()) - std::max(s0, 0.0);
      if (overlap > 0.5 * std::min(s1 - s0, (t.b - t.a).norm())) duplicate = true;
    }
    if (duplicate) return std::nullopt;
    // The rendered profile: the measured one within the trace (|d| <= w), tapered to 0
    // over the next pixel (beyond it, only noise and background remain).
    tr.profile.resize(band.cols);
    for (int c = 0; c < band.cols; ++c) {
      const double ad = std::abs(band.d(c));
      const double taper = ad <= w ? 1.0 : ad >= w + 1 ? 0.0 : 1.0 - (ad - w);
      tr.profile[c] = float(std::max(0.0, taper * q[c]));
    }
    tr.peak = peak;
    const Vec2 n = line.normal(), e = line.along();
    tr.a = line.rho * n + (band.s0 + first) * e;
    tr.b = line.rho * n + (band.s0 + last - 1) * e;
    return tr;
  }
  return std::nullopt;
}

} // namespace

CoilEstimate estimateCoilTraces(const cv::Mat& L, const CoilTraceOptions& o, const cv::Mat& ignore) {
  CoilEstimate out;
  out.image = cv::Mat::zeros(L.size(), CV_32F);
  if (L.empty() || L.type() != CV_32FC1 || !(o.traceWidthPx > 0)) return out;
  const int k = std::max(1, o.level);
  const double w = o.traceWidthPx;

  // 1. Ridge pixels at level k: the stronger (negative) Hessian curvature across a bright
  // line, its orientation from the same Hessian.
  const cv::Mat Lk = downsampleLevel(L, k);
  cv::Mat g;
  const double sr = std::max(0.8, 0.5 * w / k);
  cv::GaussianBlur(Lk, g, cv::Size(0, 0), sr, sr, cv::BORDER_REPLICATE);
  cv::Mat ignoreK;
  if (!ignore.empty())
    cv::resize(ignore(cv::Rect(0, 0, Lk.cols * k, Lk.rows * k)), ignoreK, Lk.size(), 0, 0, cv::INTER_NEAREST);
  // The across-line eigenvector is kept and its angle taken only where a pixel votes (an
  // atan2 for every ridge pixel cost a third of this step).
  cv::Mat strength(g.size(), CV_32F, cv::Scalar(0)), across(g.size(), CV_64FC2, cv::Scalar(0, 0));
  std::vector<float> lap;
  lap.reserve(size_t(g.total() / 4 + 1));
  for (int y = 1; y + 1 < g.rows; ++y) {
    const float* a = g.ptr<float>(y - 1);
    const float* b = g.ptr<float>(y);
    const float* c = g.ptr<float>(y + 1);
    float* s = strength.ptr<float>(y);
    cv::Vec2d* t = across.ptr<cv::Vec2d>(y);
    for (int x = 1; x + 1 < g.cols; ++x) {
      const double dxx = b[x - 1] - 2 * b[x] + b[x + 1], dyy = a[x] - 2 * b[x] + c[x];
      const double dxy = 0.25 * (c[x + 1] - c[x - 1] - a[x + 1] + a[x - 1]);
      if (((x ^ y) & 1) == 0 && (y & 1) == 0) lap.push_back(float(dxx + dyy));
      const double m = 0.5 * (dxx + dyy), r = std::sqrt(0.25 * (dxx - dyy) * (dxx - dyy) + dxy * dxy);
      const double l1 = m - r, l2 = m + r; // l1 <= l2
      if (l1 >= 0 || std::abs(l2) > 0.5 * std::abs(l1)) continue;
      s[x] = float(-l1);
      // The eigenvector of l1 (across the line): (dxy, l1 - dxx), or (l1 - dyy, dxy).
      const double nx = std::abs(dxx - l1) < std::abs(dyy - l1) ? dxy : l1 - dyy;
      const double ny = std::abs(dxx - l1) < std::abs(dyy - l1) ? l1 - dxx : dxy;
      t[x] = cv::Vec2d(nx, ny);
    }
  }
  // A curvature's noise from the Laplacian's; a noiseless image has none: a floor.
  double strongest;
  cv::minMaxLoc(strength, nullptr, &strongest);
  const double sigma = std::max(robustSigma(lap) / std::sqrt(6.0), 1e-3 * strongest) + 1e-12;

  // 2. Hough vote of each ridge pixel near its own orientation (+-8 degrees: the
  // orientation of a faint line's pixel is noisy), weighted by its strength in sigmas.
  const double diag = std::hypot(g.cols, g.rows);
  const int rhoBins = int(2 * diag) + 3;
  std::vector<float> acc(size_t(kThetaBins) * rhoBins, 0.0f);
  std::vector<double> cosT(kThetaBins), sinT(kThetaBins);
  for (int i = 0; i < kThetaBins; ++i)
    cosT[i] = std::cos(M_PI * i / kThetaBins), sinT[i] = std::sin(M_PI * i / kThetaBins);
  const int spread = 16;
  for (int y = 1; y + 1 < g.rows; ++y) {
    const float* s = strength.ptr<float>(y);
    const cv::Vec2d* t = across.ptr<cv::Vec2d>(y);
    const uchar* ig = ignoreK.empty() ? nullptr : ignoreK.ptr<uchar>(y);
    for (int x = 1; x + 1 < g.cols; ++x) {
      const double z = s[x] / sigma;
      if (z < 1.5 || (ig && ig[x])) continue;
      const float wgt = float(std::min(z, 4.0));
      double th = std::atan2(t[x][1], t[x][0]);
      if (th < 0) th += M_PI;
      if (th >= M_PI) th -= M_PI;
      const int c = int(float(th) / M_PI * kThetaBins + 0.5); // (>= 0: rounds as lround)
      for (int j = c - spread; j <= c + spread; ++j) {
        const int i = (j + kThetaBins) % kThetaBins; // theta and theta + pi are one line
        const double rho = x * cosT[i] + y * sinT[i];
        const int rb = int(rho + diag + 1.5); // (>= 0)
        acc[size_t(i) * rhoBins + rb] += wgt;
      }
    }
  }
  // 3. Peaks: local maxima above what a line of minLength pixels of weak ridge would
  // collect, strongest first, neighbours in (theta, rho) suppressed.
  const double minLenK = o.minLengthPx / k;
  // (Noise alone collects a few units along a line: a few percent of pixels vote, into
  // a tenth of the directions.)
  const double peakMin = 0.5 * minLenK;
  struct Peak {
    double value;
    int ti, ri;
  };
  std::vector<Peak> peaks;
  for (int i = 0; i < kThetaBins; ++i)
    for (int r = 2; r + 2 < rhoBins; ++r) {
      const float v = acc[size_t(i) * rhoBins + r];
      if (v < peakMin) continue;
      bool isMax = true;
      for (int di = -2; di <= 2 && isMax; ++di)
        for (int dr = -2; dr <= 2; ++dr) {
          if (!di && !dr) continue;
          const int ii = (i + di + kThetaBins) % kThetaBins;
          const bool wrap = (i + di < 0) || (i + di >= kThetaBins);
          const int rr = wrap ? rhoBins - 1 - (r + dr) : r + dr;
          if (rr < 0 || rr >= rhoBins) continue;
          const float u = acc[size_t(ii) * rhoBins + rr];
          if (u > v || (u == v && (di < 0 || (di == 0 && dr < 0)))) {
            isMax = false;
            break;
          }
        }
      if (isMax) peaks.push_back({v, i, r});
    }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.value > b.value; });
  // One line collects votes over a few degrees and its width: keep the strongest peak
  // within 3 degrees and one trace width (the refinement finds the exact line).
  {
    std::vector<Peak> kept;
    const int dt = 6, dr = std::max(2, int(std::ceil(w / k)));
    for (const Peak& p : peaks) {
      bool near = false;
      for (const Peak& q : kept) {
        int di = std::abs(p.ti - q.ti), rr = std::abs(p.ri - q.ri);
        if (di > kThetaBins / 2)
          di = kThetaBins - di, rr = std::abs(p.ri - (rhoBins - 1 - q.ri)); // across theta = 0 / pi
        if (di <= dt && rr <= dr) near = true;
      }
      if (!near) kept.push_back(p);
      if (int(kept.size()) >= 4 * o.maxTraces) break;
    }
    peaks = kept;
  }

  // 4. Each line: first followed on level k with the gates loosened (a quarter of the
  // samples: most candidate lines are noise or anatomy and end here), then, when it passes
  // there, at full resolution from the same Hough line, where the stretch and its profile
  // are measured. On the level a trace is k times narrower and its chunks hold k^2 fewer
  // pixels of k times less noise: their amplitudes' significance is the same.
  FollowParams full;
  full.w = w;
  full.minLength = o.minLengthPx;
  full.snrMin = o.minProfileSnr;
  FollowParams coarse;
  coarse.w = std::max(1.0, w / k);
  coarse.pad = 4.0 / k;
  coarse.minLength = 0.85 * o.minLengthPx / k;
  coarse.snrMin = 0.7 * o.minProfileSnr;
  coarse.chunkLen = std::max(6, 24 / k);
  coarse.sub = std::max(3, 6 / k);
  coarse.oddMax = 0.4;
  coarse.sideMax = 1.2;
  coarse.kinkMin = 0.4;
  coarse.wideMax = 0.8;
  coarse.step = 1.0; // (only whether the line holds a stretch is taken from the level)
  // The level's verdicts first, every candidate on its own (on the available cores).
  std::vector<std::optional<CoilTrace>> onLevel(peaks.size());
  if (k > 1)
    parallelFor(long(peaks.size()), o.threads > 0 ? o.threads : defaultThreadCount(), [&](long b, long e) {
      for (long i = b; i < e; ++i) {
        const Peak& pk = peaks[size_t(i)];
        onLevel[size_t(i)] =
            followLine(Lk, ignoreK, Line{M_PI * pk.ti / kThetaBins, pk.ri - diag - 1}, coarse, nullptr);
      }
    });
  std::vector<CoilTrace>& traces = out.traces;
  for (size_t pi = 0; pi < peaks.size(); ++pi) {
    const Peak& pk = peaks[pi];
    if (int(traces.size()) >= o.maxTraces) break;
    const double th = M_PI * pk.ti / kThetaBins, rhoK = pk.ri - diag - 1;
    Line line{th, k * rhoK + 0.5 * (k - 1) * (std::cos(th) + std::sin(th))};
    // A line already taken (its centre within w and direction within 2 degrees) is skipped.
    bool known = false;
    for (const CoilTrace& t : traces) {
      const Vec2 dir = (t.b - t.a).normalized();
      const double ang = std::acos(std::min(1.0, std::abs(dir.dot(line.along()))));
      const Vec2 mid = 0.5 * (t.a + t.b);
      if (ang < 2 * M_PI / 180 && std::abs(mid.dot(line.normal()) - line.rho) < w) known = true;
    }
    if (known) continue;
    // The whole line at full resolution, not only the stretch the level found: a line may
    // hold two stretches (the Hough peaks of one line are merged), and the longest at full
    // resolution is taken (confined to the level's, the registration test lost two).
    if (k > 1 && !onLevel[pi]) continue;
    if (std::optional<CoilTrace> tr = followLine(L, ignore, line, full, &traces)) traces.push_back(*tr);
  }

  // 5. Render every stretch: the profile at each pixel's distance from its centre line,
  // over its length (ends tapered over one trace width).
  for (const CoilTrace& t : traces) {
    // d was measured along the line's normal (cos theta, sin theta) = (e.y, -e.x).
    const Vec2 e = (t.b - t.a).normalized(), n(e.y(), -e.x());
    const double len = (t.b - t.a).norm(), halfP = 0.5 * (t.profile.size() - 1) * t.profileStepPx;
    const double reach = halfP + 1;
    const int x0 = std::max(0, int(std::floor(std::min(t.a.x(), t.b.x()) - reach - w)));
    const int x1 = std::min(L.cols - 1, int(std::ceil(std::max(t.a.x(), t.b.x()) + reach + w)));
    const int y0 = std::max(0, int(std::floor(std::min(t.a.y(), t.b.y()) - reach - w)));
    const int y1 = std::min(L.rows - 1, int(std::ceil(std::max(t.a.y(), t.b.y()) + reach + w)));
    for (int y = y0; y <= y1; ++y) {
      float* row = out.image.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        const Vec2 p = Vec2(x, y) - t.a;
        const double s = p.dot(e), d = p.dot(n);
        if (std::abs(d) >= halfP || s < -0.5 * w || s > len + 0.5 * w) continue;
        const double end = s < 0.5 * w ? (s + 0.5 * w) / w : s > len - 0.5 * w ? (len + 0.5 * w - s) / w : 1.0;
        const double f = (d + halfP) / t.profileStepPx;
        const int i = std::min(int(f), int(t.profile.size()) - 2);
        const double a = f - i;
        row[x] += float(std::clamp(end, 0.0, 1.0) * ((1 - a) * t.profile[i] + a * t.profile[i + 1]));
      }
    }
  }
  return out;
}

} // namespace mtfn

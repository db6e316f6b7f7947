#include "Evaluation/TailStatistics.h"

#include <algorithm>

namespace mtfn {

Tail tailOf(std::vector<double> v) {
  Tail t;
  t.n = v.size();
  if (v.empty()) return t;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least q of the sample at or below it.
  auto rank = [&](double q) { return v[std::min(v.size() - 1, size_t(std::max(1.0, std::ceil(q * v.size()))) - 1)]; };
  t.p50 = rank(0.5);
  t.p99 = rank(0.99);
  t.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  t.mean = sum / double(v.size());
  return t;
}

namespace {
// Log bins for TailAccumulator: 1e-9 .. 1e9 (errors in mm, latencies in ms), 0.5 % wide.
constexpr double kBinLo = 1e-9, kBinRatio = 1.005;
const double kLogRatio = std::log(kBinRatio);
const size_t kBins = size_t(std::ceil(std::log(1e18) / std::log(kBinRatio))) + 1;
size_t binOf(double x) {
  return size_t(std::clamp(std::floor(std::log(x / kBinLo) / kLogRatio), 0.0, double(kBins - 1)));
}
} // namespace

void TailAccumulator::add(double x) {
  ++n_;
  sum_ += x;
  max_ = std::max(max_, x);
  if (bins_.empty()) {
    exact_.push_back(x);
    if (exact_.size() > kExact) toHistogram();
    return;
  }
  if (!(x > 0)) ++nonPositive_;
  else ++bins_[binOf(x)];
}

void TailAccumulator::toHistogram() {
  bins_.assign(kBins, 0);
  for (double x : exact_) {
    if (!(x > 0)) ++nonPositive_;
    else ++bins_[binOf(x)];
  }
  exact_.clear();
  exact_.shrink_to_fit();
}

Tail TailAccumulator::tail() const {
  if (bins_.empty()) return tailOf(exact_);
  Tail t;
  t.n = n_;
  t.max = max_;
  t.mean = sum_ / double(n_);
  // Nearest rank as tailOf: the bin holding the ceil(q n)-th value, at its geometric centre.
  auto rank = [&](double q) {
    const uint64_t want = std::max<uint64_t>(1, uint64_t(std::ceil(q * double(n_))));
    uint64_t seen = nonPositive_;
    if (seen >= want) return 0.0;
    for (size_t b = 0; b < bins_.size(); ++b) {
      seen += bins_[b];
      if (seen >= want) return std::min(max_, kBinLo * std::pow(kBinRatio, double(b) + 0.5));
    }
    return max_;
  };
  t.p50 = rank(0.5);
  t.p99 = rank(0.99);
  return t;
}

} // namespace mtfn

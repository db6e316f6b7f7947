#pragma once
// The tail of a sample (p50, p99, max, mean, n), exact from all values or in bounded memory
// from a stream: latencies and tip errors of a navigation session of any length.
#include <cmath>
#include <cstdint>
#include <vector>

namespace mtfn {

/// In the values' unit; NaN for an empty sample.
struct Tail {
  double p50 = NAN, p99 = NAN, max = NAN, mean = NAN;
  size_t n = 0;
};
/// Nearest rank (the smallest value with at least q of the sample at or below it). Finite values.
Tail tailOf(std::vector<double> values);

/// A Tail of a stream of values in bounded memory, for sessions of any length: exact (the
/// values kept) up to kExact values, then a histogram of log-spaced bins 0.5 % wide, so p50
/// and p99 are within 0.25 % (relative) and mean, max and n stay exact. Finite values;
/// those <= 0 (an error of exactly 0) share the lowest bin.
class TailAccumulator {
public:
  static constexpr size_t kExact = 8192;
  void add(double value);
  Tail tail() const;

private:
  void toHistogram();
  std::vector<double> exact_;
  std::vector<uint64_t> bins_; ///< empty while exact
  uint64_t n_ = 0, nonPositive_ = 0;
  double sum_ = 0, max_ = -INFINITY;
};

} // namespace mtfn

// Evaluation/TailStatistics: nearest-rank tails, exact and streamed in bounded memory; the
// streamed one against the exact one over the same values (an independent computation:
// sorting every value).
#include <gtest/gtest.h>
#include <random>
#include "Evaluation/TailStatistics.h"

using namespace mtfn;

TEST(EvaluationTailStatistics, NearestRankOnASmallSample) {
  const Tail t = tailOf({5, 1, 4, 2, 3, 6, 7, 8, 9, 10});
  EXPECT_EQ(t.n, 10u);
  EXPECT_EQ(t.p50, 5.0); // the 5th of 10
  EXPECT_EQ(t.p99, 10.0);
  EXPECT_EQ(t.max, 10.0);
  EXPECT_DOUBLE_EQ(t.mean, 5.5);
  EXPECT_TRUE(std::isnan(tailOf({}).p50));
  EXPECT_EQ(tailOf({}).n, 0u);
}

TEST(EvaluationTailStatistics, StreamIsExactWhileSmallAndWithinHalfAPercentWhenLarge) {
  std::mt19937 rng(3);
  std::lognormal_distribution<double> latency(-0.7, 0.9); // ms: p50 0.5, a long tail
  TailAccumulator acc;
  std::vector<double> all;
  for (size_t i = 0; i < TailAccumulator::kExact; ++i) {
    all.push_back(latency(rng));
    acc.add(all.back());
  }
  {
    const Tail a = acc.tail(), e = tailOf(all);
    EXPECT_EQ(a.p50, e.p50);
    EXPECT_EQ(a.p99, e.p99);
    EXPECT_EQ(a.n, e.n);
  }
  acc.add(0.0); // an error of exactly 0 counts at the bottom
  all.push_back(0.0);
  for (int i = 0; i < 200000; ++i) {
    all.push_back(latency(rng));
    acc.add(all.back());
  }
  const Tail a = acc.tail(), e = tailOf(all);
  EXPECT_EQ(a.n, e.n);
  EXPECT_EQ(a.max, e.max);
  EXPECT_NEAR(a.mean, e.mean, 1e-9 * e.mean);
  EXPECT_NEAR(a.p50, e.p50, 0.0026 * e.p50);
  EXPECT_NEAR(a.p99, e.p99, 0.0026 * e.p99);
  EXPECT_NE(a.p50, e.p50) << "past kExact the values are binned, not kept";
}

// The one parallel loop (core/parallel.hpp, on oneTBB): every index runs
// exactly once, results written by index have the same bits for 1, 2 and 8
// threads (8 is more than this machine's cores: capped, no oneTBB warning),
// at most `threads` items run at once, and an exception in an item
// reaches the caller (the std::thread pool it replaced terminated the process).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/parallel.hpp"

namespace qcd {
namespace {

/// A deterministic, unevenly long item: a partial sum whose length varies with i.
double item(int i) {
  double s = 0.0;
  for (int k = 1; k <= 2000 + 137 * (i % 29); ++k) s += std::sin(0.001 * k * (i + 1)) / k;
  return s;
}

TEST(Parallel, EveryIndexOnceAndTheSameBitsForAnyThreadCount) {
  const int n = 500;
  std::vector<double> one(n), two(n), eight(n);
  std::vector<std::atomic<int>> runs(n);
  parallel_for(n, 1, [&](int i) { one[std::size_t(i)] = item(i); });
  parallel_for(n, 2, [&](int i) {
    two[std::size_t(i)] = item(i);
    runs[std::size_t(i)]++;
  });
  parallel_for(n, 8, [&](int i) { eight[std::size_t(i)] = item(i); });
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(runs[std::size_t(i)].load(), 1) << i;
    EXPECT_EQ(one[std::size_t(i)], two[std::size_t(i)]) << i;
    EXPECT_EQ(one[std::size_t(i)], eight[std::size_t(i)]) << i;
  }
}

TEST(Parallel, NoMoreItemsAtOnceThanThreads) {
  std::atomic<int> running{0}, peak{0};
  parallel_for(200, 2, [&](int i) {
    const int now = ++running;
    for (int seen = peak.load(); now > seen && !peak.compare_exchange_weak(seen, now);) {
    }
    (void)item(i);
    --running;
  });
  EXPECT_GE(peak.load(), 1);
  EXPECT_LE(peak.load(), 2);
}

TEST(Parallel, AnExceptionInAnItemReachesTheCaller) {
  EXPECT_THROW(parallel_for(1000, 2,
                            [&](int i) {
                              if (i == 10) throw std::runtime_error("item 10");
                              (void)item(i);
                            }),
               std::runtime_error);
  EXPECT_THROW(parallel_for(3, 1, [](int i) { if (i == 1) throw std::runtime_error("serial"); }), std::runtime_error);
}

}  // namespace
}  // namespace qcd

// core/distributed.hpp and core/bytes.hpp in one process (issue 20; the
// mpirun runs are in tests/app/test_montecarlo.cpp and the verify CLI tests):
//  - bytes round-trip bit for bit, NaN payloads, infinities and -0 included;
//  - distributed_for accepts every item in index order whatever the threads,
//    skips the items its work left undone, stops starting items once
//    interrupted, and rethrows an item's own exception.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/bytes.hpp"
#include "core/distributed.hpp"

namespace qcd {
namespace {

TEST(Bytes, RoundTripBitForBit) {
  const double nan_payload = [] {
    std::uint64_t bits = 0x7ff8000000c0ffeeull;
    double d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }();
  const std::vector<double> v{-0.0, std::numeric_limits<double>::infinity(), nan_payload, 1e-310, 0.1};
  ByteWriter w;
  w.put(v).put(std::string("descent settle_x")).put(std::optional<double>{}).put(std::optional<double>{2.5});
  w.put(std::int32_t(-7));
  const std::string bytes = w.take();
  ByteReader r(bytes);
  std::vector<double> back;
  std::string s;
  std::optional<double> none, some;
  r.get(back);
  r.get(s);
  r.get(none);
  r.get(some);
  EXPECT_EQ(r.get<std::int32_t>(), -7);
  EXPECT_TRUE(r.done());
  ASSERT_EQ(back.size(), v.size());
  EXPECT_EQ(std::memcmp(back.data(), v.data(), v.size() * sizeof(double)), 0);
  EXPECT_EQ(s, "descent settle_x");
  EXPECT_FALSE(none.has_value());
  EXPECT_EQ(some.value(), 2.5);
  const std::string truncated = bytes.substr(0, 5);
  ByteReader short_read(truncated);
  EXPECT_THROW(short_read.get(back), std::runtime_error);
}

TEST(DistributedFor, OneProcessAcceptsEveryItemInIndexOrder) {
  EXPECT_EQ(distributed_rank(), 0);
  EXPECT_EQ(distributed_size(), 1);
  for (int threads : {1, 2, 8}) {
    std::vector<int> order;
    std::vector<double> values;
    distributed_for(
        100, threads, nullptr,
        [](int i) -> std::optional<std::string> {
          if (i % 10 == 3) return std::nullopt;  // left undone
          ByteWriter w;
          w.put(std::sqrt(double(i)));
          return w.take();
        },
        [&](int i, const std::string& b) {
          order.push_back(i);
          values.push_back(ByteReader(b).get<double>());
        });
    ASSERT_EQ(order.size(), 90u);
    for (std::size_t k = 0; k < order.size(); ++k) {
      EXPECT_NE(order[k] % 10, 3);
      if (k) {
        EXPECT_LT(order[k - 1], order[k]);
      }
      EXPECT_EQ(values[k], std::sqrt(double(order[k])));
    }
  }
}

TEST(DistributedFor, StopsStartingItemsOnceInterrupted) {
  std::atomic<bool> stop{false};
  std::atomic<int> started{0};
  long last_progress = 0;
  int accepted = 0;
  distributed_for(
      1000, 1, &stop,
      [&](int i) -> std::optional<std::string> {
        ++started;
        if (i == 9) stop.store(true);
        return std::string("x");
      },
      [&](int, const std::string&) { ++accepted; }, [&](long done) { last_progress = done; });
  EXPECT_EQ(started.load(), 10);  // items 0..9, none after the flag
  EXPECT_EQ(accepted, 10);
  EXPECT_EQ(last_progress, 10);
}

TEST(DistributedFor, RethrowsAnItemsOwnException) {
  EXPECT_THROW(distributed_for(
                   20, 2, nullptr,
                   [](int i) -> std::optional<std::string> {
                     if (i == 13) throw std::invalid_argument("item 13");
                     return std::string();
                   },
                   [](int, const std::string&) {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace qcd

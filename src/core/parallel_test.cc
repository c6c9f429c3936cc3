#include "core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace jointdq {
namespace {

TEST(ParallelFor, CallsEveryIndexExactlyOnce) {
  for (const int threads : {1, 4}) {
    constexpr int kN = 1000;
    std::vector<std::atomic<int>> calls(kN);
    ParallelFor(kN, threads, [&](int i) { ++calls[static_cast<size_t>(i)]; });
    for (int i = 0; i < kN; ++i) {
      EXPECT_EQ(calls[static_cast<size_t>(i)].load(), 1)
          << "index " << i << ", threads " << threads;
    }
  }
}

TEST(ParallelFor, NoIndicesNoCalls) {
  for (const int threads : {1, 4}) {
    std::atomic<int> calls{0};
    ParallelFor(0, threads, [&](int) { ++calls; });
    EXPECT_EQ(calls.load(), 0) << threads;
  }
}

TEST(ParallelFor, RethrowsOnTheCallersThread) {
  for (const int threads : {1, 4}) {
    std::atomic<int> calls{0};
    EXPECT_THROW(ParallelFor(100, threads,
                             [&](int i) {
                               ++calls;
                               if (i == 7) throw std::runtime_error("seven");
                             }),
                 std::runtime_error);
    // Inline the loop stops at the throw; on threads the other indices still run.
    EXPECT_EQ(calls.load(), threads == 1 ? 8 : 100) << threads;
  }
}

}  // namespace
}  // namespace jointdq

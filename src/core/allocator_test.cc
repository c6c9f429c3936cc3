#include "core/allocator.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <vector>

namespace jointdq {
namespace {

TEST(Allocator, SettingsApplyWithGlibcAndMemoryStillWorks) {
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  EXPECT_TRUE(KeepFreedMemoryForReuse());
#else
  EXPECT_FALSE(KeepFreedMemoryForReuse());
#endif
  // Blocks on both sides of the 32 MB threshold are allocated, written, freed and reused.
  for (int round = 0; round < 3; ++round) {
    for (size_t mb : {1u, 20u, 40u}) {
      std::vector<unsigned char> block(mb << 20, static_cast<unsigned char>(round + 1));
      EXPECT_EQ(block.front(), round + 1);
      EXPECT_EQ(block.back(), round + 1);
    }
  }
}

// Resident memory of this process in MB (Linux), or -1.
double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = -1;
  if (!(statm >> pages >> resident)) return -1;
  return resident * 4096.0 / (1 << 20);
}

// What the settings keep, ReturnFreedMemory hands back: freed blocks stay resident until then.
TEST(Allocator, FreedMemoryIsKeptUntilReturned) {
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  ASSERT_TRUE(KeepFreedMemoryForReuse());
  if (ResidentMb() < 0) GTEST_SKIP() << "no /proc/self/statm";
  ReturnFreedMemory();
  const double before = ResidentMb();
  {
    // 300 MB in 75 blocks of 4 MB, every page written, then freed.
    std::vector<std::unique_ptr<std::vector<unsigned char>>> blocks;
    for (int i = 0; i < 75; ++i) {
      blocks.push_back(std::make_unique<std::vector<unsigned char>>(4u << 20, 1));
    }
  }
  const double kept = ResidentMb();
  EXPECT_GE(PeakResidentMegabytes(), kept - 1);
  EXPECT_GT(kept, before + 250) << "freed memory was handed back at once";
  ReturnFreedMemory();
  EXPECT_LT(ResidentMb(), before + 50) << "ReturnFreedMemory kept " << ResidentMb() - before;
#else
  ReturnFreedMemory();  // a no-op
#endif
}

}  // namespace
}  // namespace jointdq

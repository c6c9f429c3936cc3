#include "core/allocator.h"

#include <gtest/gtest.h>

#include <cstdlib>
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

}  // namespace
}  // namespace jointdq

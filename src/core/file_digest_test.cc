#include "core/file_digest.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace jointdq {
namespace {

class FileDigestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_digest_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  fs::path dir_;
};

TEST_F(FileDigestTest, SameBytesAnywhereSameDigest) {
  std::string big(3 * (1 << 20) + 5, '\0');  // over several read blocks, with a ragged tail
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>((i * 2654435761u) >> 13);
  const auto a = FileDigest(Write("a.mp4", big));
  const auto b = FileDigest(Write("moved.mp4", big));
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  EXPECT_EQ(a->size(), 16u);
  // One byte changed, anywhere, or one byte more or less: another digest.
  for (size_t at : {size_t{0}, big.size() / 2, big.size() - 1}) {
    std::string c = big;
    c[at] = static_cast<char>(c[at] ^ 1);
    EXPECT_NE(*FileDigest(Write("c.mp4", c)), *a) << at;
  }
  EXPECT_NE(*FileDigest(Write("d.mp4", big + std::string(1, '\0'))), *a);
  EXPECT_NE(*FileDigest(Write("e.mp4", big.substr(0, big.size() - 1))), *a);
}

TEST_F(FileDigestTest, ShortAndEmptyFilesAndPaddingAreTold) {
  const auto empty = FileDigest(Write("empty", ""));
  const auto zero = FileDigest(Write("zero", std::string(1, '\0')));
  const auto zeros = FileDigest(Write("zeros", std::string(8, '\0')));
  ASSERT_TRUE(empty && zero && zeros);
  EXPECT_NE(*empty, *zero);
  EXPECT_NE(*zero, *zeros);
  // Swapped words.
  EXPECT_NE(*FileDigest(Write("ab", "AAAAAAAABBBBBBBB")),
            *FileDigest(Write("ba", "BBBBBBBBAAAAAAAA")));
}

TEST_F(FileDigestTest, UnreadableFileHasNone) {
  EXPECT_FALSE(FileDigest(dir_ / "missing.mp4").has_value());
}

}  // namespace
}  // namespace jointdq

#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path FreshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("jointdq_core_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

size_t CountEntries(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, WritesContentAndLeavesNoTemporary) {
  auto dir = FreshDir("writes");
  WriteTextFileAtomically(dir / "a.json", "{\"x\": 1}\n");
  EXPECT_EQ(Slurp(dir / "a.json"), "{\"x\": 1}\n");
  EXPECT_EQ(CountEntries(dir), 1u);
}

TEST(AtomicFile, FailedWriteKeepsOldFileAndRemovesTemporary) {
  auto dir = FreshDir("fails");
  WriteTextFileAtomically(dir / "a.json", "old");
  EXPECT_THROW(WriteFileAtomically(dir / "a.json",
                                   [](std::ostream& out) {
                                     out << "half";
                                     throw InputError("boom");
                                   }),
               InputError);
  EXPECT_EQ(Slurp(dir / "a.json"), "old");
  EXPECT_EQ(CountEntries(dir), 1u);
}

TEST(AtomicFile, MissingFolderIsAnInputErrorNamingThePath) {
  auto dir = FreshDir("missing");
  try {
    WriteTextFileAtomically(dir / "nope" / "a.json", "x");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
}

}  // namespace
}  // namespace jointdq

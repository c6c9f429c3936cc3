#include "core/folder_lock.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

#include "core/error.h"

namespace jointdq {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir() {
  const fs::path d = fs::temp_directory_path() / "jointdq_folder_lock_test";
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string RefusalOf(const fs::path& dir) {
  try {
    (void)FolderLock::Acquire(dir / "lock", dir, "report folder");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FolderLock, ASecondHolderIsRefusedUntilTheFirstLetsGo) {
  const fs::path dir = FreshDir();
  {
    const FolderLock held = FolderLock::Acquire(dir / "lock", dir, "report folder");
    const std::string why = RefusalOf(dir);
    EXPECT_NE(why.find("another jointdq (process " + std::to_string(::getpid()) + ")"),
              std::string::npos)
        << why;
    EXPECT_NE(why.find("is writing this report folder"), std::string::npos) << why;
    EXPECT_NE(why.find(dir.string()), std::string::npos) << why;
  }
  EXPECT_EQ(RefusalOf(dir), "");  // released with its holder
}

TEST(FolderLock, AKilledHolderLeavesNoStaleLock) {
  const fs::path dir = FreshDir();
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const FolderLock held = FolderLock::Acquire(dir / "lock", dir, "report folder");
    (void)::write(ready[1], "x", 1);
    ::pause();  // until killed
    ::_exit(0);
  }
  char c;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_NE(RefusalOf(dir).find("process " + std::to_string(child)), std::string::npos);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_EQ(RefusalOf(dir), "");
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST(FolderLock, AFolderThatCannotHoldTheLockFileIsAnError) {
  EXPECT_NE(RefusalOf("/no/such/folder").find("cannot create the lock file"), std::string::npos);
}

}  // namespace
}  // namespace jointdq

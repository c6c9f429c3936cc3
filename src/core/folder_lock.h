// An exclusive lock on a folder for the length of a run, so a second jointdq writing the same
// folder refuses at once instead of interleaving its files with the first's. It is an advisory
// flock(2) on a lock file inside the folder: the kernel drops it when the holder exits, however
// it exits (a SIGKILL leaves no stale lock behind).
#pragma once

#include <filesystem>
#include <string>

namespace jointdq {

class FolderLock {
 public:
  // Locks `lock_file` (created when missing) and writes this process's id into it. Throws
  // InputError naming `folder` when another process holds the lock (with its id when it wrote
  // one) or the file cannot be created. `what` names the folder in the message ("report folder").
  static FolderLock Acquire(const std::filesystem::path& lock_file,
                            const std::filesystem::path& folder, const std::string& what);

  FolderLock(FolderLock&& other) noexcept;
  FolderLock& operator=(FolderLock&& other) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();  // releases the lock (the lock file stays: removing it would race a waiter)

 private:
  explicit FolderLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace jointdq

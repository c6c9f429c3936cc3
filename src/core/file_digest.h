// A digest of a file's contents, for deciding whether work done on a file is still valid: the
// same bytes give the same digest wherever the file lies and whatever its modification time.
// Not cryptographic; a change of any byte or of the length changes it.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace jointdq {

// 16 hex digits of a 64-bit hash of the whole file, read in blocks; nullopt when the file cannot
// be read.
[[nodiscard]] std::optional<std::string> FileDigest(const std::filesystem::path& path);

}  // namespace jointdq

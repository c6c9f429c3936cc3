// Atomic output files: a reader never sees a half-written report or mesh.
//
// The content is written to a temporary file in the destination's folder and renamed over the
// destination only after it was written and flushed completely. If writing fails or throws, the
// temporary file is removed and the destination is left as it was.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace jointdq {

// Calls `write(stream)` on a temporary file beside `path`, then renames it to `path`.
// Throws InputError naming `path` if the folder is missing or not writable, or if `write` fails.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// Convenience for text outputs (JSON, CSV, HTML).
void WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text);

// Why writing `path` may have failed, for the message: "its folder ... no longer exists", "the
// folder is read-only", "the disk is full (N kB free)", or "" when none of these shows.
[[nodiscard]] std::string WriteFailureCause(const std::filesystem::path& path);

}  // namespace jointdq

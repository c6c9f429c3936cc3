// H.264 MP4 from numbered PNG frames, by the ffmpeg command-line tool (libx264).
#pragma once

#include <filesystem>

namespace jointdq::synth {

// Encodes `frames_dir`/0000.png, 0001.png, ... at `fps` into `mp4` (written atomically).
// Single-threaded and bit-exact flags make the file reproducible. Throws InputError when ffmpeg
// is missing or fails.
void EncodeVideo(const std::filesystem::path& frames_dir, int fps,
                 const std::filesystem::path& mp4);

}  // namespace jointdq::synth

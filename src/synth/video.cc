#include "synth/video.h"

#include <spawn.h>
#include <sys/wait.h>

#include <string>
#include <vector>

#include "core/error.h"

extern char** environ;

namespace jointdq::synth {

void EncodeVideo(const std::filesystem::path& frames_dir, int fps,
                 const std::filesystem::path& mp4) {
  std::filesystem::path tmp = mp4;
  tmp += ".tmp.mp4";
  const std::vector<std::string> args = {"ffmpeg",
                                         "-nostdin",
                                         "-hide_banner",
                                         "-loglevel",
                                         "error",
                                         "-y",
                                         "-framerate",
                                         std::to_string(fps),
                                         "-i",
                                         (frames_dir / "%04d.png").string(),
                                         "-c:v",
                                         "libx264",
                                         "-preset",
                                         "medium",
                                         "-crf",
                                         "18",
                                         "-pix_fmt",
                                         "yuv420p",
                                         "-threads",
                                         "1",
                                         "-x264-params",
                                         "threads=1",
                                         "-map_metadata",
                                         "-1",
                                         "-fflags",
                                         "+bitexact",
                                         "-flags",
                                         "+bitexact",
                                         "-movflags",
                                         "+faststart",
                                         tmp.string()};
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, "ffmpeg", nullptr, nullptr, argv.data(), environ) != 0) {
    throw FileError(mp4, "cannot encode the video: ffmpeg was not found (install ffmpeg)");
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::error_code ec;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::filesystem::remove(tmp, ec);
    throw FileError(mp4, "cannot encode the video: ffmpeg failed (exit status " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
  std::filesystem::rename(tmp, mp4, ec);
  if (ec) throw FileError(mp4, "cannot write: " + ec.message());
}

}  // namespace jointdq::synth

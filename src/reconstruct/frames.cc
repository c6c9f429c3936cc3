#include "reconstruct/frames.h"

#include <fmt/core.h>
#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/image_files.h"
#include "io/image_header.h"

namespace jointdq::reconstruct {

std::vector<std::filesystem::path> ListImages(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw FileError(dir, "no such folder");
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    if (IsImageFile(e.path())) {
      CheckImageSize(e.path());  // a header claiming 10^10 pixels is refused before decoding
      out.push_back(e.path());
    }
  }
  if (ec) throw FileError(dir, "cannot list the folder: " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty())
    throw FileError(dir, "the folder holds no images (" + ImageExtensionsText() + ")");
  return out;
}

namespace {

// Refuses a video whose frames (as its header states them, or as decoded) or frame count are
// over the limits; unknown figures (0, negative) pass.
void CheckVideoLimits(const std::filesystem::path& video, double width, double height,
                      double frames) {
  if (width > 0 && height > 0 && width * height > static_cast<double>(kMaxVideoFramePixels)) {
    throw FileError(video, fmt::format("its frames are {:.0f} x {:.0f} pixels, over the limit of "
                                       "{} megapixels jointdq reads from a video",
                                       width, height, kMaxVideoFramePixels / 1'000'000));
  }
  if (frames > static_cast<double>(kMaxVideoFrames)) {
    throw FileError(video, fmt::format("holds {:.0f} frames or more, over the limit of {} (10 "
                                       "minutes at 60 fps); film one joint per video, or cut it "
                                       "with ffmpeg -ss START -t SECONDS",
                                       frames, kMaxVideoFrames));
  }
}

}  // namespace

void VideoKeyframeOptions::Check() const {
  if (max_keyframes < 2) throw InputError("--keyframes must be at least 2");
  if (analysis_width < 16) throw InputError("the keyframe analysis width must be at least 16 px");
}

double Sharpness(const void* cv_mat_gray) {
  const cv::Mat& gray = *static_cast<const cv::Mat*>(cv_mat_gray);
  cv::Mat lap;
  cv::Laplacian(gray, lap, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev);
  return stddev[0] * stddev[0];
}

std::vector<std::filesystem::path> ExtractVideoKeyframes(const std::filesystem::path& video,
                                                         const std::filesystem::path& out_dir,
                                                         const VideoKeyframeOptions& options) {
  options.Check();
  // Pass 1: sharpness of every frame at a small size (frames are not kept in memory). FFmpeg
  // only: the GStreamer and camera backends probe devices and leak at exit.
  std::vector<double> sharpness;
  {
    cv::VideoCapture cap(video.string(), cv::CAP_FFMPEG);
    if (!cap.isOpened()) throw FileError(video, "cannot open the video (unknown format?)");
    CheckVideoLimits(video, cap.get(cv::CAP_PROP_FRAME_WIDTH), cap.get(cv::CAP_PROP_FRAME_HEIGHT),
                     cap.get(cv::CAP_PROP_FRAME_COUNT));
    cv::Mat frame, small, gray;
    while (cap.read(frame)) {
      CheckVideoLimits(video, frame.cols, frame.rows, static_cast<double>(sharpness.size() + 1));
      const double f = static_cast<double>(options.analysis_width) / frame.cols;
      cv::resize(frame, small, cv::Size(), f, f, cv::INTER_AREA);
      cv::cvtColor(small, gray, cv::COLOR_BGR2GRAY);
      sharpness.push_back(Sharpness(&gray));
    }
  }
  if (sharpness.empty()) throw FileError(video, "the video has no readable frames");
  const int n = static_cast<int>(sharpness.size());
  const int spans = std::min(options.max_keyframes, n);
  std::vector<int> chosen;
  for (int s = 0; s < spans; ++s) {
    const int lo = static_cast<int>(static_cast<long>(s) * n / spans);
    const int hi = std::max(lo + 1, static_cast<int>(static_cast<long>(s + 1) * n / spans));
    chosen.push_back(static_cast<int>(
        std::max_element(sharpness.begin() + lo, sharpness.begin() + hi) - sharpness.begin()));
  }
  // Pass 2: write the chosen frames.
  std::filesystem::create_directories(out_dir);
  std::vector<std::filesystem::path> paths;
  cv::VideoCapture cap(video.string(), cv::CAP_FFMPEG);
  cv::Mat frame;
  size_t next = 0;
  for (int i = 0; i < n && next < chosen.size() && cap.read(frame); ++i) {
    if (i != chosen[next]) continue;
    const std::filesystem::path p = out_dir / fmt::format("{:04d}.png", next);
    if (!cv::imwrite(p.string(), frame)) {
      const std::string cause = WriteFailureCause(p);
      std::error_code ec;
      std::filesystem::remove(p, ec);  // no half-written keyframe
      throw FileError(p, "cannot write the keyframe" + (cause.empty() ? "" : ": " + cause));
    }
    paths.push_back(p);
    ++next;
  }
  return paths;
}

}  // namespace jointdq::reconstruct

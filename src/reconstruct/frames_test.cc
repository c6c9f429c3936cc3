#include "reconstruct/frames.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/error.h"

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("jointdq_frames_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Runs ffmpeg quietly; false when it fails.
bool Ffmpeg(const std::string& args) {
  return std::system(("ffmpeg -loglevel error -y " + args + " </dev/null").c_str()) == 0;
}

std::string RefusalOf(const fs::path& video, const fs::path& out) {
  try {
    (void)ExtractVideoKeyframes(video, out, VideoKeyframeOptions{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(VideoLimits, AVideoWithMoreFramesThanTheLimitIsRefusedBeforeDecoding) {
  const fs::path dir = FreshDir("long");
  // 61 s at 600 fps: 36600 frames, over the 36000 limit.
  ASSERT_TRUE(Ffmpeg("-f lavfi -i color=c=gray:s=16x16:r=600 -t 61 -c:v mpeg4 -q:v 31 " +
                     (dir / "long.mp4").string()));
  const std::string why = RefusalOf(dir / "long.mp4", dir / "frames");
  EXPECT_NE(why.find("long.mp4"), std::string::npos) << why;
  EXPECT_NE(why.find("over the limit of 36000"), std::string::npos) << why;
  EXPECT_FALSE(fs::exists(dir / "frames")) << "nothing is written for a refused video";
}

TEST(VideoLimits, FramesOverFortyMegapixelsAreRefused) {
  const fs::path dir = FreshDir("big");
  ASSERT_TRUE(Ffmpeg("-f lavfi -i color=c=gray:s=8192x5120 -frames:v 1 -c:v mjpeg " +
                     (dir / "big.avi").string()));
  const std::string why = RefusalOf(dir / "big.avi", dir / "frames");
  EXPECT_NE(why.find("8192 x 5120"), std::string::npos) << why;
  EXPECT_NE(why.find("40 megapixels"), std::string::npos) << why;
}

TEST(VideoLimits, AnImageFolderWithAHugeHeaderIsRefusedByName) {
  const fs::path dir = FreshDir("images");
  ASSERT_TRUE(cv::imwrite((dir / "0000.png").string(), cv::Mat(4, 4, CV_8UC3)));
  ASSERT_TRUE(cv::imwrite((dir / "0001.png").string(), cv::Mat(4, 4, CV_8UC3)));
  std::fstream f(dir / "0001.png", std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(16);
  f.write("\x00\x01\x86\xA0\x00\x01\x86\xA0", 8);  // IHDR: 100000 x 100000
  f.close();
  try {
    (void)ListImages(dir);
    FAIL() << "the folder was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("0001.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("over the limit"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointdq::reconstruct

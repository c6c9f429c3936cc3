#include "reconstruct/orientation.h"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <cmath>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/error.h"

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

// A 4 x 3 picture whose every pixel differs, so any turn or mirror shows.
cv::Mat Asymmetric(int w = 4, int h = 3) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 20, y * 40, x + y * w);
  }
  return m;
}

std::string Name(int i) { return fmt::format("p{}", i); }

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// A point seen by the camera lands, in the turned picture, where the turned intrinsics put it.
TEST(Orientation, TurnedIntrinsicsFollowThePixels) {
  const CameraIntrinsics k{40, 30, 50, 52, 21.5, 13.0, 0.01, -0.002};
  const Eigen::Vector3d p(0.3, -0.2, 1.0);
  const Eigen::Vector2d uv = k.Project(p);
  for (int o = 1; o <= 8; ++o) {
    const PixelTurn t = TurnForExifOrientation(o);
    const CameraIntrinsics kt = TurnedIntrinsics(k, t);
    EXPECT_EQ(kt.width, t.SwapsSides() ? 30 : 40) << o;
    // Where pixel uv goes: turn a picture with one marked pixel.
    cv::Mat marked = cv::Mat::zeros(30, 40, CV_8UC1);
    marked.at<uint8_t>(static_cast<int>(std::lround(uv.y())),
                       static_cast<int>(std::lround(uv.x()))) = 255;
    cv::Point at;
    cv::minMaxLoc(ApplyTurn(marked, t), nullptr, nullptr, nullptr, &at);
    // The turned camera projects the point, seen from a camera turned (or mirrored) as the
    // picture, to that pixel.
    Eigen::Vector3d q = p;
    if (t.mirrored) q.x() = -q.x();
    for (int r = 0; r < t.cw_degrees / 90; ++r) q = Eigen::Vector3d(-q.y(), q.x(), q.z());
    const Eigen::Vector2d uvt = kt.Project(q);
    EXPECT_NEAR(uvt.x(), at.x, 0.5 + 1e-9) << o;  // within the marked pixel
    EXPECT_NEAR(uvt.y(), at.y, 0.5 + 1e-9) << o;
  }
}

class OrientFramesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "jointdq_orientation_test";
    dir_ /= ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // A JPEG of `pixels` with EXIF Orientation `orientation` (0: none) and FocalLength `focal`.
  fs::path Photo(const std::string& name, const cv::Mat& pixels, int orientation,
                 double focal = 4.0) {
    const fs::path p = dir_ / "in" / (name + ".jpg");
    cv::imwrite(p.string(), pixels, {cv::IMWRITE_JPEG_QUALITY, 100});
    auto file = Exiv2::ImageFactory::open(p.string());
    file->readMetadata();
    Exiv2::ExifData exif;
    exif["Exif.Image.Make"] = "Test";
    exif["Exif.Image.Model"] = "Phone";
    if (focal > 0)
      exif["Exif.Photo.FocalLength"] = Exiv2::URational(static_cast<int>(focal * 10), 10);
    if (orientation != 0) exif["Exif.Image.Orientation"] = static_cast<uint16_t>(orientation);
    file->setExifData(exif);
    file->writeMetadata();
    return p;
  }
  static cv::Mat Stored(const fs::path& p) {
    return cv::imread(p.string(), cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  }
  static cv::Mat Read(const fs::path& p) { return cv::imread(p.string(), cv::IMREAD_COLOR); }
  fs::path dir_;
};

// As a phone stores them: the sensor's pixels, held upright (6) for most, sideways (1) for two.
TEST_F(OrientFramesTest, PhoneHeldEitherWayGivesOneCameraAsTheSensorStoresIt) {
  const cv::Mat sensor = Asymmetric(40, 30);
  std::vector<fs::path> in;
  for (int i = 0; i < 6; ++i) in.push_back(Photo(Name(i), sensor, i % 3 ? 6 : 1));
  // As read with EXIF applied they differ in size: what the reconstruction used to refuse.
  EXPECT_NE(Read(in[0]).size(), Read(in[1]).size());

  const OrientedFrames o = OrientFrames(in, dir_ / "frames");
  ASSERT_EQ(o.frames.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(o.frames[i], dir_ / "frames" / (Name(i) + ".png"));
    EXPECT_TRUE(o.orientation[i].rewritten);
    EXPECT_EQ(o.orientation[i].source, in[i]);
    EXPECT_EQ(o.orientation[i].exif_orientation, i % 3 ? 6 : 1);
    EXPECT_EQ(o.orientation[i].stored_width, 40);
    // Every frame the same picture of the sensor: the pixels as stored, whichever way up.
    EXPECT_TRUE(o.orientation[i].turn.Identity()) << i;
    EXPECT_TRUE(Same(Read(o.frames[i]), Stored(in[i]))) << i;
  }
  EXPECT_TRUE(o.sensor_turn.Identity());
}

// All held one way: shown as their tag says, read in place.
TEST_F(OrientFramesTest, AllHeldOneWayAreShownAsTheirTagSays) {
  const cv::Mat sensor = Asymmetric(40, 30);
  std::vector<fs::path> in;
  for (int i = 0; i < 4; ++i) in.push_back(Photo(Name(i), sensor, 6));
  const OrientedFrames o = OrientFrames(in, dir_ / "frames");
  EXPECT_EQ(o.frames, in);
  EXPECT_FALSE(fs::exists(dir_ / "frames"));
  EXPECT_EQ(o.sensor_turn, (PixelTurn{90, false}));
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(o.orientation[i].turn, (PixelTurn{90, false}));
    EXPECT_EQ(Read(o.frames[i]).size(), cv::Size(30, 40));
  }
}

// Pixels turned by software, with the tag that shows them as the others: read in place.
TEST_F(OrientFramesTest, TurnedPixelsWithTheirTagAreReadInPlace) {
  const cv::Mat sensor = Asymmetric(40, 30);
  std::vector<fs::path> in;
  cv::Mat turned;
  cv::rotate(sensor, turned, cv::ROTATE_90_COUNTERCLOCKWISE);  // shown upright by tag 6
  for (int i = 0; i < 6; ++i) {
    in.push_back(i % 3 == 0 ? Photo(Name(i), turned, 6) : Photo(Name(i), sensor, 0));
  }
  const OrientedFrames o = OrientFrames(in, dir_ / "frames");
  EXPECT_EQ(o.frames, in);
  EXPECT_FALSE(fs::exists(dir_ / "frames"));
  for (int i = 0; i < 6; ++i) {
    EXPECT_FALSE(o.orientation[i].rewritten);
    EXPECT_EQ(Read(o.frames[i]).size(), cv::Size(40, 30)) << i;
    EXPECT_EQ(o.orientation[i].turn, i % 3 == 0 ? (PixelTurn{90, false}) : PixelTurn{}) << i;
  }
}

// Frames of another size or another EXIF focal length are other cameras, each oriented on its
// own: numbered by first frame, a frame without a focal length joining the camera of its size.
TEST_F(OrientFramesTest, FramesOfSeveralCamerasAreToldApart) {
  const cv::Mat sensor = Asymmetric(40, 30);
  cv::Mat turned;
  cv::rotate(sensor, turned, cv::ROTATE_90_CLOCKWISE);
  const std::vector<fs::path> photos = {
      Photo("a", sensor, 1, 4.0),              // camera 0
      Photo("b", Asymmetric(50, 30), 6, 6.0),  // camera 1: another phone, held upright
      Photo("c", sensor, 1, 12.0),             // camera 2: the same size, zoomed
      Photo("d", sensor, 0, 0),                // camera 0: no EXIF focal length, its size
      Photo("e", Asymmetric(50, 30), 6, 6.0),  // camera 1
      Photo("f", turned, 6, 4.0),              // camera 0: stored turned, tag upright
  };
  const OrientedFrames o = OrientFrames(photos, dir_ / "frames");
  EXPECT_EQ(o.NumCameras(), 3);
  EXPECT_EQ(o.camera_of_frame, (std::vector<int>{0, 1, 2, 0, 1, 0}));
  ASSERT_EQ(o.camera_labels.size(), 3u);
  EXPECT_NE(o.camera_labels[1].find("6 mm"), std::string::npos) << o.camera_labels[1];
  EXPECT_NE(o.camera_labels[1].find("50x30"), std::string::npos) << o.camera_labels[1];
  // Camera 1, all held upright, is shown upright; camera 0's turned frame goes back to the
  // sensor's pixels.
  EXPECT_EQ(o.orientation[1].turn, (PixelTurn{90, false}));
  EXPECT_TRUE(o.orientation[0].turn.Identity());
  EXPECT_EQ(o.orientation[5].turn, ThenTurn(TurnForExifOrientation(6), PixelTurn{}));
  for (size_t i = 0; i < photos.size(); ++i) {
    const cv::Mat frame = cv::imread(o.frames[i].string(), cv::IMREAD_COLOR);
    const bool wide = o.CameraOf(i) != 1;
    EXPECT_EQ(frame.cols > frame.rows, wide) << photos[i];
  }
}

TEST_F(OrientFramesTest, FramesThatCannotBeOrientedAreRefusedByName) {
  const cv::Mat sensor = Asymmetric(40, 30);
  cv::Mat turned;
  cv::rotate(sensor, turned, cv::ROTATE_90_CLOCKWISE);
  const fs::path a = Photo("a", sensor, 1), b = Photo("b", sensor, 1);
  auto expect_refused = [&](const fs::path& bad, const std::string& words) {
    try {
      (void)OrientFrames({a, b, bad}, dir_ / "frames");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(bad.filename().string()), std::string::npos) << m;
      EXPECT_NE(m.find(words), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
    EXPECT_FALSE(fs::exists(dir_ / "frames"));
  };
  expect_refused(Photo("no_tag", turned, 1), "no EXIF orientation says which way");
  expect_refused(Photo("untagged", turned, 0), "no EXIF orientation says which way");
  expect_refused(Photo("nine", sensor, 9), "EXIF orientation 9 is not one of 1-8");
  // Beside a second camera, a frame of a third size without an EXIF focal length.
  const fs::path other = Photo("other", Asymmetric(50, 30), 1, 6.0);
  try {
    (void)OrientFrames({a, b, other, Photo("lone", Asymmetric(60, 30), 1, 0)}, dir_ / "frames");
    ADD_FAILURE() << "a lone frame without EXIF focal length was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lone.jpg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot be calibrated"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadExifOrientation(Photo("none", sensor, 0)), 0);
  EXPECT_EQ(ReadExifOrientation(Photo("eight", sensor, 8)), 8);
}

}  // namespace
}  // namespace jointdq::reconstruct

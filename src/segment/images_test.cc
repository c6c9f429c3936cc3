#include "segment/images.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace jointdq::segment {
namespace {

std::filesystem::path TempDir() {
  auto d = std::filesystem::temp_directory_path() / "jointdq_segment_images_test";
  std::filesystem::create_directories(d);
  return d;
}

TEST(Images, PolygonMaskCoversItsArea) {
  AnnotatedImage a;
  a.image = "x.png";
  a.polygons = {{{10, 10}, {30, 10}, {30, 20}, {10, 20}}};  // 20 x 10 px, pixel-edge coordinates
  const cv::Mat m = ReadDamageMask(a, {64, 48});
  EXPECT_EQ(cv::countNonZero(m), 200);
  EXPECT_EQ(m.at<std::uint8_t>(15, 20), 255);
  EXPECT_EQ(m.at<std::uint8_t>(5, 5), 0);
}

TEST(Images, PolygonOutsideTheImageIsAnError) {
  AnnotatedImage a;
  a.image = "frame_0007.png";
  a.polygons = {{{10, 10}, {300, 10}, {30, 20}}};
  try {
    (void)ReadDamageMask(a, {64, 48});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame_0007.png"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos);
  }
}

TEST(Images, RleIsColumnMajor) {
  AnnotatedImage a;
  a.image = "x.png";
  a.rles = {{3, 4, {4, 2, 6}}};  // pixels 4, 5 in column-major order: (x=1, y=1), (x=1, y=2)
  const cv::Mat m = ReadDamageMask(a, {4, 3});
  EXPECT_EQ(cv::countNonZero(m), 2);
  EXPECT_EQ(m.at<std::uint8_t>(1, 1), 255);
  EXPECT_EQ(m.at<std::uint8_t>(2, 1), 255);
  a.rles = {{3, 5, {4, 2, 6}}};
  EXPECT_THROW((void)ReadDamageMask(a, {4, 3}), InputError);
}

TEST(Images, MaskFileOfWrongSize) {
  const auto p = TempDir() / "m.png";
  cv::imwrite(p.string(), cv::Mat::zeros(10, 10, CV_8U));
  AnnotatedImage a;
  a.image = "x.png";
  a.mask = p;
  EXPECT_THROW((void)ReadDamageMask(a, {12, 10}), InputError);
  EXPECT_EQ(ReadDamageMask(a, {10, 10}).size(), cv::Size(10, 10));
}

TEST(Images, CorruptImageNamesTheFile) {
  const auto p = TempDir() / "corrupt.jpg";
  std::ofstream(p) << "not a jpeg";
  try {
    (void)ReadImageBgr(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt.jpg: cannot decode"), std::string::npos);
  }
}

TEST(Images, WorkingSizeKeepsAspect) {
  EXPECT_EQ(WorkingSize({1920, 1080}, 768), cv::Size(768, 432));
  EXPECT_EQ(WorkingSize({1080, 1920}, 768), cv::Size(432, 768));
}

TEST(Images, TensorsArePaddedAndNormalised) {
  cv::Mat img(40, 70, CV_8UC3, cv::Scalar(255, 0, 127));  // BGR
  const torch::Tensor t = ToInputTensor({img});
  EXPECT_EQ(t.sizes(), (std::vector<int64_t>{1, 3, 64, 96}));
  EXPECT_NEAR(t[0][0][5][5].item<float>(), (127 / 255.0 - 0.5) / 0.25, 1e-5);  // R
  EXPECT_NEAR(t[0][2][5][5].item<float>(), (1.0 - 0.5) / 0.25, 1e-5);          // B
  EXPECT_EQ(t[0][0][50][80].item<float>(), 0.0f);                              // padding
  cv::Mat mask = cv::Mat::zeros(40, 70, CV_8U);
  mask.at<std::uint8_t>(3, 4) = 255;
  const torch::Tensor y = ToTargetTensor({mask});
  EXPECT_EQ(y.sum().item<float>(), 1.0f);
  EXPECT_EQ(y[0][0][3][4].item<float>(), 1.0f);
}

}  // namespace
}  // namespace jointdq::segment

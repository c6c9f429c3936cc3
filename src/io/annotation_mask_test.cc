#include "io/annotation_mask.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path TempDir() {
  auto d = std::filesystem::temp_directory_path() / "jointdq_annotation_mask_test";
  std::filesystem::create_directories(d);
  return d;
}

TEST(AnnotationMask, PolygonMaskCoversItsArea) {
  AnnotatedImage a;
  a.image = "x.png";
  a.polygons = {{{10, 10}, {30, 10}, {30, 20}, {10, 20}}};  // 20 x 10 px, pixel-edge coordinates
  const cv::Mat m = ReadDamageMask(a, {64, 48});
  EXPECT_EQ(cv::countNonZero(m), 200);
  EXPECT_EQ(m.at<std::uint8_t>(15, 20), 255);
  EXPECT_EQ(m.at<std::uint8_t>(5, 5), 0);
}

TEST(AnnotationMask, PolygonOutsideTheImageIsAnError) {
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

TEST(AnnotationMask, RleIsColumnMajor) {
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

TEST(AnnotationMask, MaskFileOfWrongSize) {
  const auto p = TempDir() / "m.png";
  cv::imwrite(p.string(), cv::Mat::zeros(10, 10, CV_8U));
  AnnotatedImage a;
  a.image = "x.png";
  a.mask = p;
  EXPECT_THROW((void)ReadDamageMask(a, {12, 10}), InputError);
  EXPECT_EQ(ReadDamageMask(a, {10, 10}).size(), cv::Size(10, 10));
}

}  // namespace
}  // namespace jointdq

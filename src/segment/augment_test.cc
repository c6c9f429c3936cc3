#include "segment/augment.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace jointdq::segment {
namespace {

TEST(Augment, ReproducibleFromSeedAndShaped) {
  cv::Mat img(200, 300, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::Mat mask = cv::Mat::zeros(200, 300, CV_8U);
  cv::rectangle(mask, {100, 80, 40, 30}, 255, cv::FILLED);
  AugmentOptions o;
  o.crop_size = 128;
  const AugmentedSample a = Augment(img, mask, o, 42);
  const AugmentedSample b = Augment(img, mask, o, 42);
  const AugmentedSample c = Augment(img, mask, o, 43);
  EXPECT_EQ(a.bgr.size(), cv::Size(128, 128));
  EXPECT_EQ(cv::norm(a.bgr, b.bgr, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.bgr, c.bgr, cv::NORM_L1), 0);
  // Masks stay binary.
  cv::Mat not_binary = (a.mask != 0) & (a.mask != 255);
  EXPECT_EQ(cv::countNonZero(not_binary), 0);
}

TEST(Augment, DamageCropsFindTheDamage) {
  cv::Mat img(400, 600, CV_8UC3, cv::Scalar(120, 120, 120));
  cv::Mat mask = cv::Mat::zeros(400, 600, CV_8U);
  cv::rectangle(mask, {500, 300, 20, 20}, 255, cv::FILLED);
  AugmentOptions o;
  o.crop_size = 128;
  o.damage_crop_probability = 1.0;
  int with_damage = 0;
  for (int s = 0; s < 20; ++s) with_damage += cv::countNonZero(Augment(img, mask, o, s).mask) > 0;
  EXPECT_GE(with_damage, 18);
}

}  // namespace
}  // namespace jointdq::segment

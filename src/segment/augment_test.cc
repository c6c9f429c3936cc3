#include "segment/augment.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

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

TEST(Augment, RegionCentredCropsSeeSmallSpallsAsOftenAsLargeOnes) {
  // A 200x200 spall and a 4x4 one far from it.
  cv::Mat img(600, 900, CV_8UC3, cv::Scalar(120, 120, 120));
  cv::Mat mask = cv::Mat::zeros(600, 900, CV_8U);
  cv::rectangle(mask, {50, 50, 200, 200}, 255, cv::FILLED);
  cv::rectangle(mask, {800, 500, 4, 4}, 255, cv::FILLED);
  AugmentOptions o;
  o.crop_size = 128;
  o.min_scale = o.max_scale = 1.0;
  o.flips = false;
  o.damage_crop_probability = 1.0;
  auto small_seen = [&](const std::string& centre) {
    o.damage_centre = centre;
    int seen = 0;
    for (int s = 0; s < 60; ++s) {
      const AugmentedSample a = Augment(img, mask, o, s);
      // Only the small spall can give a crop with a little damage in it.
      const int n = cv::countNonZero(a.mask);
      seen += n > 0 && n <= 16;
    }
    return seen;
  };
  EXPECT_LE(small_seen("pixel"), 2);    // 16 of 40016 damage pixels
  EXPECT_GE(small_seen("region"), 18);  // half of 60 expected
  o.damage_centre = "spall";
  EXPECT_THROW(o.Check(), std::exception);
}

TEST(Augment, AppearanceRandomisationChangesTheLookNotTheDamage) {
  cv::Mat img(160, 160, CV_8UC3, cv::Scalar(120, 130, 140));
  cv::Mat mask = cv::Mat::zeros(160, 160, CV_8U);
  cv::rectangle(mask, {60, 60, 40, 40}, 255, cv::FILLED);
  AugmentOptions plain;
  plain.crop_size = 128;
  plain.min_scale = plain.max_scale = 1.0;
  plain.blur_probability = plain.noise_probability = plain.jpeg_probability = 0;
  plain.brightness = plain.color_jitter = 0;
  AugmentOptions varied = plain;
  varied.appearance_probability = 1.0;
  double changed = 0, spread = 0;
  for (int s = 0; s < 10; ++s) {
    const AugmentedSample a = Augment(img, mask, plain, s);
    const AugmentedSample b = Augment(img, mask, varied, s);
    EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0) << s;  // the damage is where it was
    changed += cv::norm(a.bgr, b.bgr, cv::NORM_L1) / a.bgr.total();
    // The uneven light: a flat input is no longer flat.
    cv::Scalar mean, stddev;
    cv::meanStdDev(b.bgr, mean, stddev);
    spread += stddev[0];
  }
  EXPECT_GT(changed / 10, 10.0);  // grey levels per pixel, summed over channels
  EXPECT_GT(spread / 10, 2.0);
  AugmentOptions bad = plain;
  bad.appearance_probability = 1.5;
  EXPECT_THROW(bad.Check(), InputError);
}

}  // namespace
}  // namespace jointdq::segment

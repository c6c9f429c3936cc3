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

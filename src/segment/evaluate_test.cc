#include "segment/evaluate.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;

TEST(Evaluate2d, MeanPerImageAsInThePaper) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_evaluate_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "pred" / "masks");
  fs::create_directories(dir / "gt");
  // Image a: truth 100 px, prediction covers 80 of them plus 20 false -> recall 0.8, error 0.2.
  cv::Mat gt_a = cv::Mat::zeros(20, 20, CV_8U), pred_a = cv::Mat::zeros(20, 20, CV_8U);
  gt_a(cv::Rect(0, 0, 10, 10)).setTo(255);
  pred_a(cv::Rect(0, 2, 10, 10)).setTo(255);
  // Image b: perfect.
  cv::Mat gt_b = cv::Mat::zeros(20, 20, CV_8U);
  gt_b(cv::Rect(5, 5, 4, 5)).setTo(255);
  cv::imwrite((dir / "gt" / "a.png").string(), gt_a);
  cv::imwrite((dir / "gt" / "b.png").string(), gt_b);
  cv::imwrite((dir / "pred" / "masks" / "a.png").string(), pred_a);
  cv::imwrite((dir / "pred" / "masks" / "b.png").string(), gt_b);
  const Evaluation2d e = Evaluate2d(dir / "pred", dir / "gt");
  ASSERT_EQ(e.images.size(), 2u);
  EXPECT_DOUBLE_EQ(e.mean_recall, (0.8 + 1.0) / 2);
  EXPECT_DOUBLE_EQ(e.mean_error, (0.2 + 0.0) / 2);
  EXPECT_EQ(e.images_with_damage, 2u);
  EXPECT_NE(FormatTable(e).find("mean per image"), std::string::npos);
  EXPECT_DOUBLE_EQ(ToJson(e)["mean_recall"].get<double>(), 0.9);

  cv::imwrite((dir / "pred" / "masks" / "c.png").string(), gt_b);
  EXPECT_THROW((void)Evaluate2d(dir / "pred", dir / "gt"), InputError);
}

}  // namespace
}  // namespace jointdq::segment

#include "history/trend_plot.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;

Inspection At(const std::string& date, double jdi, double area_mm2) {
  Inspection in;
  in.joint_id = "J7";
  in.site = "Airport apron";
  in.date = date;
  in.report_dir = "/reports/" + date;
  in.jdi_percent = jdi;
  in.damage_area_mm2 = area_mm2;
  in.acceptable = jdi < 3;
  return in;
}

class TrendPlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_trend_plot_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  bool NoTemporaryFiles() const {
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.path().string().find(".tmp-") != std::string::npos) return false;
    }
    return true;
  }
  fs::path dir_;
};

// Centres of the blobs drawn in exactly `colour`, left to right.
std::vector<cv::Point2d> BlobCentres(const cv::Mat& img, const cv::Scalar& colour, int min_area) {
  cv::Mat mask;
  cv::inRange(img, colour, colour, mask);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids);
  std::vector<cv::Point2d> out;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) {
      out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    }
  }
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.x < b.x; });
  return out;
}

TEST_F(TrendPlotTest, WritesADecodablePngOfTheDocumentedSize) {
  const fs::path png = dir_ / "J7-trend.png";
  WriteTrendPlot(
      png, {At("2024-03-01", 0.8, 300), At("2024-06-01", 2.1, 790), At("2025-01-15", 3.6, 1350)});
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 1000u);
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, kTrendPlotWidth);
  EXPECT_EQ(img.rows, kTrendPlotHeight);
  EXPECT_TRUE(NoTemporaryFiles());
}

TEST_F(TrendPlotTest, DatesAreSpacedInProportionToDaysAndVerdictsAreColoured) {
  // Three acceptable inspections 10 and 100 days after the first, one not acceptable.
  const std::vector<Inspection> ins = {At("2024-01-01", 1.0, 375), At("2024-01-11", 1.5, 560),
                                       At("2024-04-10", 2.0, 750), At("2024-04-20", 4.0, 1500)};
  const std::vector<unsigned char> bytes = RenderTrendPlotPng(ins);
  const cv::Mat img = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const cv::Scalar green(40, 160, 40), red(30, 30, 210);
  std::vector<cv::Point2d> ok = BlobCentres(img, green, 40);
  // Drop the legend's marker (top-left corner of the JDI panel).
  ok.erase(std::remove_if(ok.begin(), ok.end(), [](auto& p) { return p.x < 110 && p.y < 140; }),
           ok.end());
  ASSERT_EQ(ok.size(), 3u);
  const double ratio = (ok[1].x - ok[0].x) / (ok[2].x - ok[0].x);
  EXPECT_NEAR(ratio, 10.0 / 100.0, 0.01);
  // Higher JDI is higher on the image (smaller row).
  EXPECT_GT(ok[0].y, ok[1].y);
  EXPECT_GT(ok[1].y, ok[2].y);
  // The not-acceptable marker is red, 10 days after the third, above the dashed line.
  std::vector<cv::Point2d> bad = BlobCentres(img, red, 40);
  bad.erase(std::remove_if(bad.begin(), bad.end(),
                           [&](auto& p) { return std::abs(p.x - ok[2].x) > 200; }),
            bad.end());
  ASSERT_FALSE(bad.empty());
  EXPECT_NEAR(bad.back().x - ok[2].x, (ok[2].x - ok[0].x) / 10.0, 2.0);
  EXPECT_LT(bad.back().y, ok[2].y);
}

TEST_F(TrendPlotTest, OneInspectionAndZeroDamageStillPlot) {
  const fs::path png = dir_ / "one.png";
  WriteTrendPlot(png, {At("2024-05-31", 0.0, 0.0)});
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, kTrendPlotWidth);
}

TEST_F(TrendPlotTest, NothingIsWrittenOnError) {
  const fs::path png = dir_ / "plot.png";
  EXPECT_THROW(WriteTrendPlot(png, {}), InputError);
  EXPECT_FALSE(fs::exists(png));
  Inspection bad_date = At("2024-02-30", 1.0, 10);
  EXPECT_THROW(WriteTrendPlot(png, {At("2024-01-01", 1, 1), bad_date}), InputError);
  Inspection nan = At("2024-02-01", std::nan(""), 10);
  EXPECT_THROW(WriteTrendPlot(png, {nan}), InputError);
  Inspection other = At("2024-02-01", 1, 10);
  other.joint_id = "J8";
  EXPECT_THROW(WriteTrendPlot(png, {At("2024-01-01", 1, 1), other}), InputError);
  EXPECT_THROW(WriteTrendPlot(png, {At("2024-01-01", 1, 1)}, 0.0), InputError);
  EXPECT_THROW(WriteTrendPlot(dir_ / "plot.jpg", {At("2024-01-01", 1, 1)}), InputError);
  EXPECT_THROW(WriteTrendPlot(dir_ / "missing" / "plot.png", {At("2024-01-01", 1, 1)}), InputError);
  EXPECT_FALSE(fs::exists(png));
  // An existing plot is left as it was.
  std::ofstream(png, std::ios::binary) << "old plot";
  EXPECT_THROW(WriteTrendPlot(png, {}), InputError);
  std::ifstream in(png, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "old plot");
  EXPECT_TRUE(NoTemporaryFiles());
}

}  // namespace
}  // namespace jointdq::history

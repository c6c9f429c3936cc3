#include "report/top_view.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "testing/analytic_meshes.h"

namespace jointdq::report {
namespace {

using testing::kConcreteGrey;
using testing::kDamageRed;
using testing::MakeGrid;
using testing::Rectangle;

const cv::Vec3b kGreen(0, 255, 0), kWhite(255, 255, 255);
const cv::Vec3b kGreyBgr(kConcreteGrey.b, kConcreteGrey.g, kConcreteGrey.r);

// Faces whose three vertices are red.
std::vector<std::uint8_t> RedFaces(const ColoredMesh& mesh) {
  std::vector<std::uint8_t> flags;
  for (const Triangle& t : mesh.triangles) {
    flags.push_back(mesh.colors[t[0]] == kDamageRed && mesh.colors[t[1]] == kDamageRed &&
                    mesh.colors[t[2]] == kDamageRed);
  }
  return flags;
}

// The pixel bounding box of `color` in `image`.
cv::Rect BoxOf(const cv::Mat& image, const cv::Vec3b& color) {
  int x0 = image.cols, y0 = image.rows, x1 = -1, y1 = -1;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      if (image.at<cv::Vec3b>(r, c) != color) continue;
      x0 = std::min(x0, c);
      y0 = std::min(y0, r);
      x1 = std::max(x1, c);
      y1 = std::max(y1, r);
    }
  }
  return x1 < 0 ? cv::Rect() : cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

cv::Rect Union(const cv::Rect& a, const cv::Rect& b) { return a | b; }

TEST(TopView, OutsideTheMeasuredWindowIsDimmed) {
  // 100 x 40 mm slab, measured over x 30..70 only.
  const ColoredMesh mesh = MakeGrid(100, 40, 1.0, {0.0, 0.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  const double px_per_mm = 2.0;
  const cv::Mat plain = RenderTopView(mesh, {}, px_per_mm);
  const cv::Mat image = RenderTopView(mesh, {}, px_per_mm, 30.0, 70.0);
  ASSERT_EQ(image.size(), plain.size());
  const cv::Rect slab = BoxOf(plain, kGreyBgr);
  const int row = slab.y + slab.height / 2;
  const auto at_mm = [&](double x) { return slab.x + static_cast<int>(x * px_per_mm); };
  EXPECT_EQ(image.at<cv::Vec3b>(row, at_mm(50)), kGreyBgr);  // inside: unchanged
  for (double x : {10.0, 90.0}) {
    const cv::Vec3b px = image.at<cv::Vec3b>(row, at_mm(x));
    EXPECT_NE(px, kGreyBgr) << "x " << x;
    EXPECT_EQ(px[0], 128 + kGreyBgr[0] / 3) << "x " << x;
  }
  // The window's ends are drawn; the background stays white.
  EXPECT_LT(image.at<cv::Vec3b>(row, at_mm(30))[0], 100);
  EXPECT_EQ(image.at<cv::Vec3b>(2, 2), kWhite);
}

TEST(TopView, DamageIsGreenAtItsPlaceNorthUp) {
  // 100 x 40 mm slab; the 30 x 8 mm damage lies at x in [20, 50], y in [28, 36] (north side).
  const ColoredMesh mesh =
      MakeGrid(100, 40, 1.0, {0.0, 0.0}, Rectangle(20, 50, 28, 36, kDamageRed));
  const double px_per_mm = 2.0;
  const cv::Mat image = RenderTopView(mesh, RedFaces(mesh), px_per_mm);
  ASSERT_EQ(image.type(), CV_8UC3);

  const cv::Rect green = BoxOf(image, kGreen);
  const cv::Rect slab = Union(BoxOf(image, kGreyBgr), green);
  EXPECT_NEAR(slab.width, 100 * px_per_mm, 2);
  EXPECT_NEAR(slab.height, 40 * px_per_mm, 2);
  EXPECT_NEAR(green.width, 30 * px_per_mm, 2);
  EXPECT_NEAR(green.height, 8 * px_per_mm, 2);
  EXPECT_NEAR(green.x - slab.x, 20 * px_per_mm, 2);
  EXPECT_NEAR(green.y - slab.y, (40 - 36) * px_per_mm, 2);  // north up: y = 36 is near the top
  // Red vertices outside damaged faces are never painted green; the corner is background.
  EXPECT_EQ(image.at<cv::Vec3b>(0, 0), kWhite);
  // The scale bar (black) lies below the slab.
  const cv::Rect bar = BoxOf(image, cv::Vec3b(0, 0, 0));
  ASSERT_FALSE(bar.empty());
  EXPECT_GT(bar.y, slab.y + slab.height);
}

TEST(TopView, HighestFaceWins) {
  ColoredMesh low = MakeGrid(10, 10, 1.0, {0.0, 0.0}, [](double, double) {
    return Rgb8{0, 0, 200};
  });
  ColoredMesh high = MakeGrid(4, 4, 1.0, {3.0, 3.0}, [](double, double) {
    return Rgb8{200, 0, 0};
  });
  testing::Transform(high, Eigen::Affine3d(Eigen::Translation3d(0, 0, 5)));
  for (bool high_first : {false, true}) {
    SCOPED_TRACE(high_first);
    ColoredMesh mesh = high_first ? high : low;
    testing::Append(mesh, high_first ? low : high);
    const cv::Mat image = RenderTopView(mesh, {}, 4.0);
    const cv::Rect red = BoxOf(image, cv::Vec3b(0, 0, 200));
    EXPECT_NEAR(red.width, 16, 1);
    EXPECT_NEAR(red.height, 16, 1);
  }
}

TEST(TopView, LongSideIsCapped) {
  const ColoredMesh mesh = MakeGrid(50, 10, 10.0, {0.0, 0.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  const cv::Mat image = RenderTopView(mesh, {}, 100.0);  // 500 mm at 100 px/mm: 50,000 px
  EXPECT_LE(std::max(image.cols, image.rows), kTopViewMaxPixels + 100);
  EXPECT_GE(image.cols, kTopViewMaxPixels);
}

TEST(TopView, BadArgumentsAreInputErrors) {
  const ColoredMesh mesh = MakeGrid(4, 4, 1.0, {0.0, 0.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  EXPECT_THROW((void)RenderTopView(mesh, {1, 0}, 1.0), InputError);
  EXPECT_THROW((void)RenderTopView(mesh, {}, 0.0), InputError);
  EXPECT_THROW((void)RenderTopView(ColoredMesh{}, {}, 1.0), InputError);
}

TEST(TopView, EncodesAsPng) {
  const ColoredMesh mesh = MakeGrid(4, 4, 1.0, {0.0, 0.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  const cv::Mat image = RenderTopView(mesh, {}, 3.0);
  const std::string png = EncodePng(image);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const cv::Mat back = cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_COLOR);
  EXPECT_EQ(back.size(), image.size());
}

}  // namespace
}  // namespace jointdq::report

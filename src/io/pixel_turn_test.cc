#include "io/pixel_turn.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <stdexcept>

namespace jointdq {
namespace {

// A picture whose every pixel differs, so any turn or mirror shows.
cv::Mat Asymmetric(int w = 4, int h = 3) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 20, y * 40, x + y * w);
  }
  return m;
}

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(PixelTurn, ExifTurnsShowStoredPixelsUpright) {
  const cv::Mat s = Asymmetric();
  // Where the stored top-left pixel is shown for each orientation (EXIF 2.3, Orientation tag):
  // 1 top-left, 2 top-right, 3 bottom-right, 4 bottom-left, 5 top-left (transposed), 6
  // top-right, 7 bottom-right, 8 bottom-left.
  const cv::Vec3b corner = s.at<cv::Vec3b>(0, 0);
  for (int o = 1; o <= 8; ++o) {
    const PixelTurn t = TurnForExifOrientation(o);
    const cv::Mat d = ApplyTurn(s, t);
    EXPECT_EQ(d.cols, o >= 5 ? 3 : 4) << o;
    EXPECT_EQ(t.SwapsSides(), o >= 5) << o;
    const int right = d.cols - 1, bottom = d.rows - 1;
    const cv::Point expected[] = {{0, 0}, {right, 0}, {right, bottom}, {0, bottom},
                                  {0, 0}, {right, 0}, {right, bottom}, {0, bottom}};
    EXPECT_EQ(d.at<cv::Vec3b>(expected[o - 1]), corner) << "orientation " << o;
  }
  EXPECT_THROW((void)TurnForExifOrientation(0), std::invalid_argument);
  EXPECT_THROW((void)TurnForExifOrientation(9), std::invalid_argument);
}

TEST(PixelTurn, ComposedTurnsEqualTurnsAppliedInTurn) {
  const cv::Mat s = Asymmetric();
  for (int a = 1; a <= 8; ++a) {
    for (int b = 1; b <= 8; ++b) {
      const PixelTurn ta = TurnForExifOrientation(a), tb = TurnForExifOrientation(b);
      EXPECT_TRUE(Same(ApplyTurn(s, ThenTurn(ta, tb)), ApplyTurn(ApplyTurn(s, ta), tb)))
          << a << " then " << b;
    }
  }
}

TEST(PixelTurn, InverseUndoesTheTurnAndTheInputIsLeftAlone) {
  const cv::Mat s = Asymmetric();
  const cv::Mat before = s.clone();
  for (int o = 1; o <= 8; ++o) {
    const PixelTurn t = TurnForExifOrientation(o);
    EXPECT_TRUE(Same(ApplyTurn(ApplyTurn(s, t), t.Inverse()), s)) << o;
    EXPECT_TRUE(ThenTurn(t, t.Inverse()).Identity()) << o;
  }
  EXPECT_TRUE(Same(s, before));
}

}  // namespace
}  // namespace jointdq

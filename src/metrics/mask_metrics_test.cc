#include "metrics/mask_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"

namespace jointdq {
namespace {

TEST(MaskMetrics, PaperRecallAndErrorByArea) {
  // Truth: 10 damage pixels. Prediction: 8 of them plus 5 false ones.
  std::vector<std::uint8_t> truth(100, 0), pred(100, 0);
  for (int i = 0; i < 10; ++i) truth[i] = 255;
  for (int i = 2; i < 15; ++i) pred[i] = 1;
  const ConfusionArea c = CompareMasks(pred, truth);
  EXPECT_EQ(c.tp, 8);
  EXPECT_EQ(c.fp, 5);
  EXPECT_EQ(c.fn, 2);
  EXPECT_EQ(c.tn, 85);
  const MaskScores s = Score(c);
  EXPECT_DOUBLE_EQ(s.recall, 0.8);
  EXPECT_DOUBLE_EQ(s.error, 0.5);
  EXPECT_DOUBLE_EQ(s.precision, 8.0 / 13.0);
  EXPECT_DOUBLE_EQ(s.iou, 8.0 / 15.0);
  EXPECT_DOUBLE_EQ(s.f1, 16.0 / 23.0);
}

TEST(MaskMetrics, ErrorCanExceedOneHundredPercent) {
  std::vector<std::uint8_t> truth = {1, 0, 0, 0}, pred = {1, 1, 1, 0};
  EXPECT_DOUBLE_EQ(Score(CompareMasks(pred, truth)).error, 2.0);
}

TEST(MaskMetrics, WeightedByArea) {
  std::vector<std::uint8_t> truth = {1, 1, 0}, pred = {1, 0, 1};
  std::vector<double> area = {2.0, 6.0, 1.0};
  const MaskScores s = Score(CompareMasks(pred, truth, area));
  EXPECT_DOUBLE_EQ(s.recall, 0.25);
  EXPECT_DOUBLE_EQ(s.error, 1.0 / 8.0);
}

TEST(MaskMetrics, EmptyTruth) {
  std::vector<std::uint8_t> none(4, 0), some = {0, 1, 0, 0};
  const MaskScores both_empty = Score(CompareMasks(none, none));
  EXPECT_TRUE(std::isnan(both_empty.recall));
  EXPECT_DOUBLE_EQ(both_empty.iou, 1.0);
  EXPECT_DOUBLE_EQ(both_empty.f1, 1.0);
  const MaskScores false_alarm = Score(CompareMasks(some, none));
  EXPECT_DOUBLE_EQ(false_alarm.iou, 0.0);
  EXPECT_DOUBLE_EQ(false_alarm.f1, 0.0);
}

TEST(MaskMetrics, SizeMismatchIsAnInputError) {
  std::vector<std::uint8_t> a(3), b(4);
  EXPECT_THROW((void)CompareMasks(a, b), InputError);
}

}  // namespace
}  // namespace jointdq

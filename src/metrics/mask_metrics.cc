#include "metrics/mask_metrics.h"

#include <limits>
#include <string>

#include "core/error.h"

namespace jointdq {
namespace {

void CheckSizes(size_t a, size_t b, const char* what) {
  if (a != b) {
    throw InputError(std::string("cannot compare masks: ") + what + " sizes differ (" +
                     std::to_string(a) + " vs " + std::to_string(b) + ")");
  }
}

}  // namespace

ConfusionArea CompareMasks(std::span<const std::uint8_t> predicted,
                           std::span<const std::uint8_t> truth) {
  CheckSizes(predicted.size(), truth.size(), "mask");
  std::uint64_t counts[4] = {0, 0, 0, 0};  // index: 2 * truth + predicted
  for (size_t i = 0; i < predicted.size(); ++i) {
    ++counts[2 * (truth[i] != 0) + (predicted[i] != 0)];
  }
  ConfusionArea c;
  c.tn = static_cast<double>(counts[0]);
  c.fp = static_cast<double>(counts[1]);
  c.fn = static_cast<double>(counts[2]);
  c.tp = static_cast<double>(counts[3]);
  return c;
}

ConfusionArea CompareMasks(std::span<const std::uint8_t> predicted,
                           std::span<const std::uint8_t> truth, std::span<const double> area) {
  CheckSizes(predicted.size(), truth.size(), "mask");
  CheckSizes(predicted.size(), area.size(), "mask and area");
  double sums[4] = {0, 0, 0, 0};
  for (size_t i = 0; i < predicted.size(); ++i) {
    sums[2 * (truth[i] != 0) + (predicted[i] != 0)] += area[i];
  }
  return {sums[3], sums[1], sums[2], sums[0]};
}

MaskScores Score(const ConfusionArea& c) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  MaskScores s;
  const double gt = c.tp + c.fn;
  const double predicted = c.tp + c.fp;
  s.recall = gt > 0 ? c.tp / gt : kNaN;
  s.error = gt > 0 ? c.fp / gt : kNaN;
  s.precision = predicted > 0 ? c.tp / predicted : kNaN;
  const double uni = c.tp + c.fp + c.fn;
  s.iou = uni > 0 ? c.tp / uni : 1.0;
  s.f1 = uni > 0 ? 2 * c.tp / (2 * c.tp + c.fp + c.fn) : 1.0;
  return s;
}

}  // namespace jointdq

#include "segment/dataset.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "core/progress.h"
#include "io/annotations.h"
#include "segment/images.h"

namespace jointdq::segment {

SegmentationDataset LoadSegmentationDataset(const std::vector<std::filesystem::path>& sources,
                                            int working_size, double val_fraction,
                                            std::uint64_t seed) {
  if (sources.empty()) throw InputError("no training data given");
  if (val_fraction < 0 || val_fraction >= 1) throw InputError("--val-fraction must be in [0, 1)");
  std::vector<AnnotatedImage> annotated;
  std::vector<int> source_of;
  for (size_t k = 0; k < sources.size(); ++k) {
    auto images = ReadAnnotatedImages(sources[k]);
    annotated.insert(annotated.end(), images.begin(), images.end());
    source_of.insert(source_of.end(), images.size(), static_cast<int>(k));
  }
  std::vector<SegmentationSample> samples;
  samples.reserve(annotated.size());
  Progress progress("loading images", annotated.size());
  for (size_t i = 0; i < annotated.size(); ++i) {
    const cv::Mat full = ReadImageBgr(annotated[i].image);
    const cv::Mat full_mask = ReadDamageMask(annotated[i], full.size());
    SegmentationSample s;
    s.image = annotated[i].image;
    s.source = source_of[i];
    const cv::Size size = WorkingSize(full.size(), working_size);
    cv::resize(full, s.bgr, size, 0, 0, cv::INTER_AREA);
    cv::Mat soft;
    cv::resize(full_mask, soft, size, 0, 0, cv::INTER_AREA);
    s.mask = soft >= 128;
    samples.push_back(std::move(s));
    progress.Update(i + 1);
  }
  progress.Finish();

  std::vector<size_t> order(samples.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(seed);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
  size_t num_val = static_cast<size_t>(std::lround(val_fraction * samples.size()));
  if (val_fraction > 0 && samples.size() >= 2) num_val = std::max<size_t>(num_val, 1);
  num_val = std::min(num_val, samples.size() - 1);
  SegmentationDataset dataset;
  for (size_t k = 0; k < order.size(); ++k) {
    (k < num_val ? dataset.validation : dataset.train).push_back(std::move(samples[order[k]]));
  }
  return dataset;
}

}  // namespace jointdq::segment

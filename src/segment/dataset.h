// Training data for the damage segmenter: annotated images from any number of sources (VIA,
// COCO, mask folders, `jointdq synth` outputs), decoded once at working resolution and split
// into training and validation sets.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace jointdq::segment {

struct SegmentationSample {
  std::filesystem::path image;
  cv::Mat bgr;     // at working resolution (longer side = working_size), CV_8UC3
  cv::Mat mask;    // same size, CV_8U, 0/255
  int source = 0;  // index of the source (in the order given) the image came from
};

struct SegmentationDataset {
  std::vector<SegmentationSample> train;
  std::vector<SegmentationSample> validation;
};

// Loads every source (see ReadAnnotatedImages) and splits by a seeded shuffle: `val_fraction`
// of the images (at least one when there are two or more) go to validation.
// Throws InputError for an empty dataset or any unreadable image, mask or annotation.
[[nodiscard]] SegmentationDataset LoadSegmentationDataset(
    const std::vector<std::filesystem::path>& sources, int working_size, double val_fraction,
    std::uint64_t seed);

}  // namespace jointdq::segment

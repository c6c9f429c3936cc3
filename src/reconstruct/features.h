// Local features (SIFT at a reduced resolution, RootSIFT descriptors) and their matching with
// the ratio test, mutual check and an essential-matrix RANSAC.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "io/colored_mesh.h"
#include "reconstruct/camera_model.h"

namespace jointdq::reconstruct {

struct FeatureOptions {
  int max_image_size = 1280;         // frames are downscaled so their longer side is at most this
  int max_features = 4000;           // strongest SIFT keypoints kept per frame
  double contrast_threshold = 0.02;  // SIFT contrast threshold (OpenCV's default is 0.04)
  void Check() const;                // throws InputError
};

struct FrameFeatures {
  std::vector<Eigen::Vector2d> keypoints;  // full-resolution pixel coordinates
  std::vector<Rgb8> colors;                // RGB at each keypoint
  cv::Mat descriptors;                     // CV_32F, one RootSIFT row per keypoint
  double working_scale = 1;                // working resolution / full resolution
  int width = 0, height = 0;               // full resolution
};

// Features of one BGR frame.
[[nodiscard]] FrameFeatures ExtractFeatures(const cv::Mat& bgr, const FeatureOptions& options);

struct MatchOptions {
  double ratio = 0.8;       // Lowe's ratio test
  int window = 6;           // sequential: frame i is matched with i+1 .. i+window
  bool exhaustive = false;  // match every pair (small unordered sets)
  int min_inliers = 30;     // a pair with fewer essential-matrix inliers is dropped
  double ransac_px = 1.0;   // RANSAC threshold in working-resolution pixels
  // Leaves the k-d forest visits per nearest-neighbour query. 16 found the same cameras as 32
  // (joint 7201: 0.039 mm RMS both, 21251 against 21020 points) in two thirds of the matching
  // time, and its bundle adjustments ran 30 % faster (docs/reconstruct.md).
  int flann_checks = 16;
  void Check() const;  // throws InputError
};

struct PairMatches {
  int i = 0, j = 0;                          // frame indices, i < j
  std::vector<std::pair<int, int>> matches;  // keypoint indices (in i, in j), geometric inliers
};

// Matches the frame pairs the options ask for on `threads` threads and keeps the verified ones
// (an essential matrix of the camera of the pair's first frame).
[[nodiscard]] std::vector<PairMatches> MatchFrames(const std::vector<FrameFeatures>& features,
                                                   const FrameCameras& cameras,
                                                   const MatchOptions& options, int threads);

}  // namespace jointdq::reconstruct

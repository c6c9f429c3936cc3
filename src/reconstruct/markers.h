// Metric scale from AprilTag tag36h11 markers of known size: corners detected in every
// registered frame (OpenCV aruco, subpixel corners), triangulated across views, side lengths
// compared with the known size.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "reconstruct/sfm.h"

namespace jointdq::reconstruct {

struct MarkerDetection {
  int frame = 0;
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // full-resolution px, aruco order
};

// Markers in one BGR frame.
[[nodiscard]] std::vector<MarkerDetection> DetectMarkers(const cv::Mat& bgr, int frame);

struct TriangulatedMarker {
  int id = 0;
  int views = 0;
  std::array<Eigen::Vector3d, 4> corners;  // model units
  [[nodiscard]] double MeanSide() const;
};

// Corners of markers seen in >= 2 registered frames (with at least 2 deg between rays).
[[nodiscard]] std::vector<TriangulatedMarker> TriangulateMarkers(
    const Reconstruction& rec, const std::vector<MarkerDetection>& detections);

struct MarkerScale {
  double mm_per_unit = 0;
  double relative_uncertainty = 0;  // standard error of the mean of the per-marker scales
  int markers_used = 0;
  double max_relative_spread = 0;  // largest |per-marker scale / mm_per_unit - 1|
};

// Scale from markers. `size_mm_by_id` gives the black square's side per id; ids absent from it
// take `default_size_mm` (<= 0: such markers are ignored). Throws InputError when no usable
// marker is found, and when markers disagree by more than `max_spread` (wrong --marker-mm?).
[[nodiscard]] MarkerScale ScaleFromMarkers(const std::vector<TriangulatedMarker>& markers,
                                           double default_size_mm,
                                           const std::map<int, double>& size_mm_by_id,
                                           double max_spread = 0.03);

}  // namespace jointdq::reconstruct

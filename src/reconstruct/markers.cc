#include "reconstruct/markers.h"

#include <fmt/core.h>
#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jointdq::reconstruct {

std::vector<MarkerDetection> DetectMarkers(const cv::Mat& bgr, int frame) {
  static const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, dict, corners, ids, params);
  std::vector<MarkerDetection> out;
  for (size_t m = 0; m < ids.size(); ++m) {
    MarkerDetection d;
    d.frame = frame;
    d.id = ids[m];
    for (int c = 0; c < 4; ++c) d.corners[c] = Eigen::Vector2d(corners[m][c].x, corners[m][c].y);
    out.push_back(d);
  }
  return out;
}

double TriangulatedMarker::MeanSide() const {
  double s = 0;
  for (int c = 0; c < 4; ++c) s += (corners[c] - corners[(c + 1) % 4]).norm();
  return s / 4;
}

std::vector<TriangulatedMarker> TriangulateMarkers(const Reconstruction& rec,
                                                   const std::vector<MarkerDetection>& detections) {
  std::map<int, std::vector<const MarkerDetection*>> by_id;
  for (const MarkerDetection& d : detections) {
    if (rec.cam_from_world[d.frame]) by_id[d.id].push_back(&d);
  }
  std::vector<TriangulatedMarker> out;
  for (const auto& [id, views] : by_id) {
    if (views.size() < 2) continue;
    TriangulatedMarker m;
    m.id = id;
    m.views = static_cast<int>(views.size());
    bool ok = true;
    for (int c = 0; c < 4 && ok; ++c) {
      std::vector<Pose> poses;
      std::vector<Eigen::Vector2d> xs;
      std::vector<Eigen::Vector3d> centers;
      for (const MarkerDetection* d : views) {
        poses.push_back(*rec.cam_from_world[d->frame]);
        xs.push_back(rec.intrinsics.Unproject(d->corners[c]));
        centers.push_back(CameraCenter(poses.back()));
      }
      m.corners[c] = TriangulateDlt(poses, xs);
      ok =
          m.corners[c].allFinite() && MaxTriangulationAngle(centers, m.corners[c]) > 2 * M_PI / 180;
    }
    if (ok) out.push_back(m);
  }
  return out;
}

MarkerScale ScaleFromMarkers(const std::vector<TriangulatedMarker>& markers, double default_size_mm,
                             const std::map<int, double>& size_mm_by_id, double max_spread) {
  std::vector<double> scales;
  for (const TriangulatedMarker& m : markers) {
    const auto it = size_mm_by_id.find(m.id);
    const double size = it != size_mm_by_id.end() ? it->second : default_size_mm;
    if (size <= 0) continue;
    const double side = m.MeanSide();
    if (side > 0) scales.push_back(size / side);
  }
  if (scales.empty()) {
    throw InputError(
        "no AprilTag tag36h11 marker was seen in two registered frames, so the model cannot be "
        "scaled to mm: show the markers in more frames, or give --assume-length-mm");
  }
  MarkerScale s;
  s.markers_used = static_cast<int>(scales.size());
  std::vector<double> sorted = scales;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  double mean = 0;
  for (double v : scales) mean += v;
  mean /= scales.size();
  double var = 0;
  for (double v : scales) {
    var += (v - mean) * (v - mean);
    s.max_relative_spread = std::max(s.max_relative_spread, std::abs(v / median - 1));
  }
  s.mm_per_unit = mean;
  s.relative_uncertainty =
      scales.size() > 1 ? std::sqrt(var / (scales.size() - 1) / scales.size()) / mean : 0.01;
  if (s.max_relative_spread > max_spread) {
    throw InputError(fmt::format(
        "the {} markers disagree on the scale by up to {:.1f}% (more than {:.1f}%): are they "
        "all of the size given by --marker-mm?",
        scales.size(), 100 * s.max_relative_spread, 100 * max_spread));
  }
  return s;
}

}  // namespace jointdq::reconstruct

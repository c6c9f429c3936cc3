#include "reconstruct/markers.h"

#include <fmt/core.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace jointdq::reconstruct {

namespace {

double Bilinear(const cv::Mat& g, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= g.cols || y0 + 1 >= g.rows) return -1;
  const double fx = x - x0, fy = y - y0;
  const float* r0 = g.ptr<float>(y0);
  const float* r1 = g.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// Sub-pixel edges of the black square: along each side, profiles across the edge (reaching a
// twelfth of the side into the black border and the white margin) give the position where the
// intensity crosses halfway between black and white; a line through those points per side, and
// the corners where adjacent lines meet. Returns false (corners unchanged) when a side fails.
bool RefineSquareCorners(const cv::Mat& gray_f, std::array<Eigen::Vector2d, 4>& corners) {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& c : corners) centre += c / 4;
  double side = 0;
  for (int c = 0; c < 4; ++c) side += (corners[c] - corners[(c + 1) % 4]).norm() / 4;
  const double reach = std::max(2.5, side / 12);
  std::array<Eigen::Vector3d, 4> lines;  // a x + b y + c = 0, (a, b) unit
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2d a = corners[e], b = corners[(e + 1) % 4];
    const Eigen::Vector2d dir = (b - a).normalized();
    Eigen::Vector2d normal(-dir.y(), dir.x());
    if (normal.dot(0.5 * (a + b) - centre) < 0) normal = -normal;  // outward
    std::vector<Eigen::Vector2d> edge;
    const int samples = std::max(6, static_cast<int>(side / 3));
    for (int k = 0; k < samples; ++k) {
      const double t = 0.2 + 0.6 * k / (samples - 1);
      const Eigen::Vector2d p = a + t * (b - a);
      const int steps = static_cast<int>(std::ceil(reach * 4));
      std::vector<double> prof;
      bool ok = true;
      for (int s = -steps; s <= steps && ok; ++s) {
        const Eigen::Vector2d q = p + normal * (s * 0.25);
        const double v = Bilinear(gray_f, q.x(), q.y());
        ok = v >= 0;
        prof.push_back(v);
      }
      if (!ok) continue;
      const double dark = *std::min_element(prof.begin(), prof.begin() + steps / 2 + 1);
      const double bright = *std::max_element(prof.end() - steps / 2 - 1, prof.end());
      if (bright - dark < 20) continue;
      const double mid = 0.5 * (dark + bright);
      int crossings = 0;
      double pos = 0;
      for (size_t s = 0; s + 1 < prof.size(); ++s) {
        if ((prof[s] - mid) * (prof[s + 1] - mid) <= 0 && prof[s] != prof[s + 1]) {
          const double f = (mid - prof[s]) / (prof[s + 1] - prof[s]);
          pos = (static_cast<double>(s) + f - steps) * 0.25;
          ++crossings;
        }
      }
      if (crossings == 1) edge.push_back(p + normal * pos);
    }
    if (edge.size() < 4) return false;
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const auto& q : edge) m += q / static_cast<double>(edge.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& q : edge) cov += (q - m) * (q - m).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d n = eig.eigenvectors().col(0);
    lines[e] = Eigen::Vector3d(n.x(), n.y(), -n.dot(m));
  }
  std::array<Eigen::Vector2d, 4> refined;
  for (int c = 0; c < 4; ++c) {
    // Corner c lies on side c-1 (from corner c-1 to c) and side c.
    const Eigen::Vector3d x = lines[(c + 3) % 4].cross(lines[c]);
    if (std::abs(x.z()) < 1e-9) return false;
    refined[c] = x.head<2>() / x.z();
    if ((refined[c] - corners[c]).norm() > 0.1 * side + 1) return false;
  }
  corners = refined;
  return true;
}

}  // namespace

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
  cv::Mat gray_f;
  if (!ids.empty()) gray.convertTo(gray_f, CV_32F);
  for (size_t m = 0; m < ids.size(); ++m) {
    MarkerDetection d;
    d.frame = frame;
    d.id = ids[m];
    for (int c = 0; c < 4; ++c) d.corners[c] = Eigen::Vector2d(corners[m][c].x, corners[m][c].y);
    RefineSquareCorners(gray_f, d.corners);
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
        xs.push_back(rec.cameras.ForFrame(d->frame).Unproject(d->corners[c]));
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
  std::vector<int> ids;  // of each scale
  for (const TriangulatedMarker& m : markers) {
    const auto it = size_mm_by_id.find(m.id);
    const double size = it != size_mm_by_id.end() ? it->second : default_size_mm;
    if (size <= 0) continue;
    const double side = m.MeanSide();
    if (side > 0) {
      scales.push_back(size / side);
      ids.push_back(m.id);
    }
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
  int farthest_id = -1;
  for (size_t i = 0; i < scales.size(); ++i) {
    const double v = scales[i];
    var += (v - mean) * (v - mean);
    if (std::abs(v / median - 1) > s.max_relative_spread) {
      s.max_relative_spread = std::abs(v / median - 1);
      farthest_id = ids[i];
    }
  }
  s.mm_per_unit = mean;
  s.relative_uncertainty =
      scales.size() > 1 ? std::sqrt(var / (scales.size() - 1) / scales.size()) / mean : 0.01;
  if (s.max_relative_spread > max_spread) {
    const std::string question =
        size_mm_by_id.empty()
            ? std::string("are they all of the size given by --marker-mm?")
            : fmt::format(
                  "is marker {}'s printed size (--marker-size {}:MM) right, and is it "
                  "flat on the slab?",
                  farthest_id, farthest_id);
    throw InputError(fmt::format(
        "the {} markers disagree on the scale by up to {:.1f}% (more than {:.1f}%), marker {} "
        "the most: {}",
        scales.size(), 100 * s.max_relative_spread, 100 * max_spread, farthest_id, question));
  }
  return s;
}

}  // namespace jointdq::reconstruct

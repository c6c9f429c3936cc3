#include "pipeline/joint_window.h"

#include <algorithm>
#include <cmath>

#include "reconstruct/reconstruct.h"

namespace jointdq::pipeline {

JointWindow ChooseJointWindow(const reconstruct::ReconstructResult& recon, double length_mm) {
  JointWindow w;
  double sum_x = 0;
  int markers = 0;
  for (const reconstruct::ReconstructedMarker& m : recon.markers) {
    double x = 0;
    for (const Eigen::Vector3d& c : m.corners_world) x += c.x() / 4;
    sum_x += x;
    ++markers;
  }
  double centre = 0;
  if (markers > 0) {
    centre = sum_x / markers;
    w.source = "markers";
  } else {
    // Camera centre C = -R^T t of each registered frame's cam_from_world [R | t].
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& pose : recon.cam_from_world) {
      if (!pose) continue;
      const Eigen::Matrix4d& m = pose->matrix();
      double cx = 0;
      for (int r = 0; r < 3; ++r) cx -= m(r, 0) * m(r, 3);
      lo = std::min(lo, cx);
      hi = std::max(hi, cx);
    }
    if (!(lo <= hi)) return w;
    centre = 0.5 * (lo + hi);
    w.source = "camera path";
  }
  if (!std::isfinite(centre)) return JointWindow{};
  w.x_from_mm = centre - 0.5 * length_mm;
  w.x_to_mm = centre + 0.5 * length_mm;
  return w;
}

}  // namespace jointdq::pipeline

#include "pipeline/joint_window.h"

#include <algorithm>
#include <cmath>

namespace jointdq::pipeline {

JointWindow ChooseJointWindow(const nlohmann::json& recon, const nlohmann::json& cameras,
                              double length_mm) {
  JointWindow w;
  double sum_x = 0;
  int markers = 0;
  for (const auto& m : recon.value("markers", nlohmann::json::array())) {
    const auto& corners = m.value("corners_world", nlohmann::json::array());
    if (corners.size() != 4) continue;
    double x = 0;
    for (const auto& c : corners) x += c.at(0).get<double>() / 4;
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
    for (const auto& f : cameras.value("frames", nlohmann::json::array())) {
      const auto& m = f.value("cam_from_world", nlohmann::json::array());
      if (m.size() < 3) continue;
      double cx = 0;
      for (int r = 0; r < 3; ++r) cx -= m.at(r).at(0).get<double>() * m.at(r).at(3).get<double>();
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

#include "core/camera_json.h"

#include <stdexcept>

#include "core/bounded_json.h"

namespace jointdq {

nlohmann::ordered_json PoseToJson(const Pose& p) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  const Eigen::Matrix4d m = p.matrix();
  for (int r = 0; r < 4; ++r) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int c = 0; c < 4; ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::ordered_json IntrinsicsToJson(const CameraIntrinsics& k) {
  return {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy},
          {"cx", k.cx},       {"cy", k.cy},         {"k1", k.k1}, {"k2", k.k2}};
}

Pose PoseFromJson(const nlohmann::json& rows) {
  if (!rows.is_array() || rows.size() != 4) throw std::runtime_error("cam_from_world is not 4x4");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 4) {
      throw std::runtime_error("cam_from_world is not 4x4");
    }
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  }
  Pose p;
  p.matrix() = m;
  return p;
}

CameraIntrinsics IntrinsicsFromJson(const nlohmann::json& j) {
  CameraIntrinsics k;
  k.width = JsonInteger(j.at("width"));
  k.height = JsonInteger(j.at("height"));
  k.fx = j.at("fx").get<double>();
  k.fy = j.at("fy").get<double>();
  k.cx = j.at("cx").get<double>();
  k.cy = j.at("cy").get<double>();
  k.k1 = j.at("k1").get<double>();
  k.k2 = j.at("k2").get<double>();
  return k;
}

}  // namespace jointdq

#include "synth/scene_json.h"

namespace jointdq::synth {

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

Pose PoseFromJson(const nlohmann::json& rows) {
  Pose p;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) p.matrix()(r, c) = rows[r][c].get<double>();
  }
  return p;
}

nlohmann::ordered_json IntrinsicsToJson(const Intrinsics& k) {
  return {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy},
          {"cx", k.cx},       {"cy", k.cy},         {"k1", k.k1}, {"k2", k.k2}};
}

Intrinsics IntrinsicsFromJson(const nlohmann::json& j) {
  Intrinsics k;
  k.width = j["width"];
  k.height = j["height"];
  k.fx = j["fx"];
  k.fy = j["fy"];
  k.cx = j["cx"];
  k.cy = j["cy"];
  k.k1 = j["k1"];
  k.k2 = j["k2"];
  return k;
}

}  // namespace jointdq::synth

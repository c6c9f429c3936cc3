#include "reconstruct/camera_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/bounded_json.h"
#include "core/error.h"

namespace jointdq::reconstruct {

FrameCameras FrameCameras::One(const CameraIntrinsics& k, int frames) {
  FrameCameras c;
  c.cameras = {k};
  c.camera_of_frame.assign(static_cast<size_t>(std::max(0, frames)), 0);
  return c;
}

bool FrameCameras::Valid() const {
  std::vector<char> used(cameras.size(), 0);
  for (int c : camera_of_frame) {
    if (c < 0 || c >= NumCameras()) return false;
    used[static_cast<size_t>(c)] = 1;
  }
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!used[c] || !cameras[c].Valid()) return false;
  }
  return true;
}

Eigen::Vector2d UndistortInto(const CameraIntrinsics& from, const CameraIntrinsics& to,
                              const Eigen::Vector2d& uv) {
  const Eigen::Vector2d n = from.Unproject(uv);
  return {to.fx * n.x() + to.cx, to.fy * n.y() + to.cy};
}

CameraIntrinsics GuessIntrinsics(int width, int height) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = kGuessedFocalPerSide * std::max(width, height);
  k.cx = width / 2.0 - 0.5;
  k.cy = height / 2.0 - 0.5;
  return k;
}

CameraIntrinsics ReadIntrinsicsFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot read the intrinsics file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  CameraIntrinsics k;
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') {
    BoundedJson parsed = ParseBoundedJson(text);
    if (!parsed.ok()) throw FileError(path, "not valid JSON: " + parsed.error);
    const nlohmann::json j = std::move(parsed.value);
    const nlohmann::json& o = j.contains("intrinsics") ? j["intrinsics"] : j;
    try {
      k.fx = o.at("fx").get<double>();
      k.fy = o.at("fy").get<double>();
      k.cx = o.at("cx").get<double>();
      k.cy = o.at("cy").get<double>();
      k.k1 = o.value("k1", 0.0);
      k.k2 = o.value("k2", 0.0);
      k.width = JsonInteger(o, "width", 0);
      k.height = JsonInteger(o, "height", 0);
    } catch (const nlohmann::json::exception&) {
      throw FileError(path, "intrinsics need numbers fx, fy, cx and cy");
    }
  } else {
    std::istringstream numbers(text);
    std::vector<double> v;
    double x = 0;
    while (numbers >> x) v.push_back(x);
    if (v.size() != 9 || v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1) {
      throw FileError(path, "expected a 3x3 camera matrix 'fx 0 cx 0 fy cy 0 0 1' or JSON");
    }
    k.fx = v[0];
    k.cx = v[2];
    k.fy = v[4];
    k.cy = v[5];
  }
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
        std::isfinite(k.cy))) {
    throw FileError(path, "focal lengths must be positive and all values finite");
  }
  return k;
}

}  // namespace jointdq::reconstruct

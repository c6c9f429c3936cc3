// The camera in JSON, as scene.json (synth) and cameras.json (reconstruct) store it: intrinsics
// {width, height, fx, fy, cx, cy, k1, k2} and cam_from_world as a 4x4 row-major matrix. One
// writer and one reader for every file, so the contracts cannot drift apart.
#pragma once

#include <nlohmann/json.hpp>

#include "core/camera.h"

namespace jointdq {

// Keys in contract order, so the files' bytes stay stable.
[[nodiscard]] nlohmann::ordered_json PoseToJson(const Pose& cam_from_world);
[[nodiscard]] nlohmann::ordered_json IntrinsicsToJson(const CameraIntrinsics& k);

// Throw std::runtime_error ("cam_from_world is not 4x4") or nlohmann::json::exception (a key
// missing, a value of the wrong type) on malformed input: the callers name the file.
[[nodiscard]] Pose PoseFromJson(const nlohmann::json& rows);
[[nodiscard]] CameraIntrinsics IntrinsicsFromJson(const nlohmann::json& j);

}  // namespace jointdq

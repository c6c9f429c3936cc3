// The camera part of the scene.json contract (docs/synth.md): intrinsics and cam_from_world as a
// 4x4 row-major matrix. Writers (keys in contract order, so output bytes stay stable) and
// readers live together so the two cannot drift apart.
#pragma once

#include <nlohmann/json.hpp>

#include "synth/camera.h"

namespace jointdq::synth {

[[nodiscard]] nlohmann::ordered_json PoseToJson(const Pose& cam_from_world);
[[nodiscard]] Pose PoseFromJson(const nlohmann::json& rows);
[[nodiscard]] nlohmann::ordered_json IntrinsicsToJson(const Intrinsics& k);
[[nodiscard]] Intrinsics IntrinsicsFromJson(const nlohmann::json& j);

}  // namespace jointdq::synth

// Independent check of the masks: projects a ground-truth mesh into a camera with a z-buffer and
// marks the pixels whose nearest face is damage. Pixel (u, v) is sampled at its centre, as the
// renderer's rays are.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "io/colored_mesh.h"
#include "synth/camera.h"

namespace jointdq::synth {

// 255 where the nearest face of `mesh` is damage (face_is_damage[f] != 0), else 0.
[[nodiscard]] std::vector<std::uint8_t> ProjectDamageMask(
    const ColoredMesh& mesh, std::span<const std::uint8_t> face_is_damage,
    const CameraIntrinsics& intrinsics, const Pose& cam_from_world);

// Intersection over union of two 0/non-zero masks; 1 when both are empty.
[[nodiscard]] double MaskIoU(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b);

}  // namespace jointdq::synth

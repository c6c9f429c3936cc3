// PLY reader (ASCII, binary little and big endian), written for the meshes pavement engineers
// bring from MeshLab, Meshroom/AliceVision, COLMAP, Open3D and CloudCompare.
//
// - Vertex positions: x, y, z of any scalar type.
// - Vertex colours: red/green/blue (or r/g/b, diffuse_red/...): uchar as is, ushort scaled to
//   0-255, float/double in [0, 1] scaled to 0-255 (or taken as 0-255 if any value exceeds 1).
// - Optional per-vertex 'damage' (0-1), written by `jointdq reconstruct`.
// - Faces: list 'vertex_indices' or 'vertex_index'; polygons are fan-triangulated, faces with
//   fewer than three vertices are dropped. Other elements and properties are skipped.
// Every read is bounds-checked: truncated or malformed files raise InputError, never crash.
#pragma once

#include <filesystem>
#include <string_view>

#include "io/colored_mesh.h"

namespace jointdq {

[[nodiscard]] ColoredMesh ReadPly(const std::filesystem::path& path);

// Parses PLY bytes held in memory; `source` names the file in error messages.
[[nodiscard]] ColoredMesh ParsePly(std::string_view bytes, const std::filesystem::path& source);

}  // namespace jointdq

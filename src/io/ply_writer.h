// PLY writer: binary little endian, float32 x y z, uchar red green blue, optional float32
// 'damage', and uchar/int32 triangle lists. MeshLab, CloudCompare, Open3D and Blender read it.
#pragma once

#include <filesystem>
#include <ostream>

#include "io/colored_mesh.h"

namespace jointdq {

// Writes `mesh` to `out` as binary PLY.
void WritePly(std::ostream& out, const ColoredMesh& mesh);

// Writes `mesh` to `path` atomically.
void WritePly(const std::filesystem::path& path, const ColoredMesh& mesh);

}  // namespace jointdq

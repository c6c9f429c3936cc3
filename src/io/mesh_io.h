// Reading and writing coloured meshes, chosen by file extension (.ply, .obj).
#pragma once

#include <filesystem>

#include "io/colored_mesh.h"

namespace jointdq {

// Reads a PLY or OBJ mesh and validates it (ValidateMesh). Throws InputError naming `path`
// for a missing, unreadable, malformed or truncated file, or an unsupported extension.
[[nodiscard]] ColoredMesh ReadMesh(const std::filesystem::path& path);

// Writes binary little-endian PLY, atomically (see WriteFileAtomically).
void WriteMesh(const std::filesystem::path& path, const ColoredMesh& mesh);

}  // namespace jointdq

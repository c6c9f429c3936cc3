// Binary glTF 2.0 (GLB) export of a coloured mesh, and the simplification that keeps the mesh
// embedded in report.html small enough for a browser.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "io/colored_mesh.h"

namespace jointdq::report {

// Faces of the mesh embedded in report.html: about 4 MB of GLB, drawn smoothly by a laptop
// browser without a GPU.
inline constexpr size_t kViewerMaxFaces = 200'000;

// One node, one mesh, one triangle primitive: POSITION (float32, the mesh's units, mm in
// jointdq's frames), COLOR_0 (RGBA unsigned byte normalized; glTF colours are linear, so the
// sRGB colours are converted and alpha is 255), _DAMAGE (float32 per-vertex damage
// probability, only when the mesh has one) and uint32 indices. The material is opaque,
// double-sided and rough. Throws InputError on an empty or invalid mesh.
[[nodiscard]] std::string MeshToGlb(const ColoredMesh& mesh);

// MeshToGlb written atomically to `path`.
void WriteGlb(const std::filesystem::path& path, const ColoredMesh& mesh);

// Vertex clustering on a uniform grid: vertices in one cell merge into one vertex at their mean
// position with their mean colour (and damage); faces that collapse or repeat are dropped and
// unused vertices removed. The cell is the smallest found (growing from an estimate from the
// surface area) that leaves at most `max_faces` faces. Returns the mesh unchanged when it has
// at most `max_faces` faces already. The bounding box shrinks by less than one cell per side.
[[nodiscard]] ColoredMesh SimplifyForViewer(const ColoredMesh& mesh, size_t max_faces);

// The sRGB -> linear conversion MeshToGlb applies to each colour channel.
[[nodiscard]] std::uint8_t SrgbToLinear8(std::uint8_t srgb);

}  // namespace jointdq::report

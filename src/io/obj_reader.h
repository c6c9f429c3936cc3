// Wavefront OBJ reader (parsing by tinyobjloader).
//
// Colours come from vertex colours (`v x y z r g b`, in 0-1, or 0-255 if any exceeds 1), or from
// the diffuse texture (map_Kd) of the face's material, sampled bilinearly at each face corner's
// UV. A vertex that is used with several UVs is split, so every face corner keeps its own colour.
// Polygons are fan-triangulated; every index is checked.
#pragma once

#include <filesystem>

#include "io/colored_mesh.h"

namespace jointdq {

[[nodiscard]] ColoredMesh ReadObj(const std::filesystem::path& path);

}  // namespace jointdq

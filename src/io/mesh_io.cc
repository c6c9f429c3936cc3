#include "io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <string>

#include "core/error.h"
#include "io/obj_reader.h"
#include "io/ply_reader.h"
#include "io/ply_writer.h"

namespace jointdq {
namespace {

std::string LowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

ColoredMesh ReadMesh(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw FileError(path, "is a folder, not a mesh");
  const std::string ext = LowerExtension(path);
  ColoredMesh mesh;
  if (ext == ".ply") {
    mesh = ReadPly(path);
  } else if (ext == ".obj") {
    mesh = ReadObj(path);
  } else {
    throw FileError(path, "unsupported mesh format '" + ext + "' (expected .ply or .obj)");
  }
  ValidateMesh(mesh, path);
  return mesh;
}

void WriteMesh(const std::filesystem::path& path, const ColoredMesh& mesh) {
  const std::string ext = LowerExtension(path);
  if (ext != ".ply") {
    throw FileError(path, "meshes are written as PLY: use a .ply file name");
  }
  WritePly(path, mesh);
}

}  // namespace jointdq

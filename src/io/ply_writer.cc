#include "io/ply_writer.h"

#include <bit>
#include <cstring>
#include <vector>

#include "core/atomic_file.h"

namespace jointdq {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY writer assumes a little-endian host");

template <typename T>
void Append(std::vector<char>& buf, T value) {
  const size_t at = buf.size();
  buf.resize(at + sizeof(T));
  std::memcpy(buf.data() + at, &value, sizeof(T));
}

}  // namespace

void WritePly(std::ostream& out, const ColoredMesh& mesh) {
  const bool with_damage = !mesh.damage.empty();
  out << "ply\nformat binary_little_endian 1.0\ncomment written by jointdq\n"
      << "element vertex " << mesh.positions.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (with_damage) out << "property float damage\n";
  out << "element face " << mesh.triangles.size() << "\n"
      << "property list uchar int vertex_indices\nend_header\n";

  std::vector<char> buf;
  buf.reserve(mesh.positions.size() * (with_damage ? 19 : 15));
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3d& p = mesh.positions[i];
    Append(buf, static_cast<float>(p.x()));
    Append(buf, static_cast<float>(p.y()));
    Append(buf, static_cast<float>(p.z()));
    const Rgb8 c = i < mesh.colors.size() ? mesh.colors[i] : Rgb8{};
    Append(buf, c.r);
    Append(buf, c.g);
    Append(buf, c.b);
    if (with_damage) Append(buf, mesh.damage[i]);
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  buf.clear();
  buf.reserve(mesh.triangles.size() * 13);
  for (const Triangle& t : mesh.triangles) {
    Append(buf, static_cast<std::uint8_t>(3));
    for (std::uint32_t v : t) Append(buf, static_cast<std::int32_t>(v));
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void WritePly(const std::filesystem::path& path, const ColoredMesh& mesh) {
  WriteFileAtomically(path, [&](std::ostream& out) { WritePly(out, mesh); });
}

}  // namespace jointdq

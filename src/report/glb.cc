#include "report/glb.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace jointdq::report {
namespace {

template <typename T>
void AppendBytes(std::vector<unsigned char>& buffer, const T& value) {
  const size_t at = buffer.size();
  buffer.resize(at + sizeof(T));
  std::memcpy(buffer.data() + at, &value, sizeof(T));
}

// Adds a buffer view over buffer[begin, end) and an accessor of `count` elements to `model`;
// returns the accessor's index.
int AddAccessor(tinygltf::Model& model, size_t begin, size_t end, int target, int component_type,
                int type, size_t count, bool normalized) {
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = begin;
  view.byteLength = end - begin;
  view.target = target;
  model.bufferViews.push_back(view);

  tinygltf::Accessor accessor;
  accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
  accessor.byteOffset = 0;
  accessor.componentType = component_type;
  accessor.type = type;
  accessor.count = count;
  accessor.normalized = normalized;
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size()) - 1;
}

struct CellKey {
  std::uint64_t packed;
  friend bool operator==(const CellKey&, const CellKey&) = default;
};
struct CellKeyHash {
  size_t operator()(const CellKey& k) const { return std::hash<std::uint64_t>{}(k.packed); }
};

struct FaceKeyHash {
  size_t operator()(const Triangle& t) const {
    std::uint64_t h = t[0];
    h = h * 0x9E3779B97F4A7C15ull ^ t[1];
    h = h * 0x9E3779B97F4A7C15ull ^ t[2];
    return std::hash<std::uint64_t>{}(h);
  }
};

// Vertex clustering with cubic cells of `cell` units anchored at `origin`.
ColoredMesh Cluster(const ColoredMesh& mesh, const Eigen::Vector3d& origin, double cell) {
  const bool with_damage = !mesh.damage.empty();
  std::unordered_map<CellKey, std::uint32_t, CellKeyHash> cluster_of_cell;
  std::vector<std::uint32_t> cluster_of_vertex(mesh.num_vertices());
  std::vector<Eigen::Vector3d> sum_position;
  std::vector<std::array<double, 3>> sum_color;
  std::vector<double> sum_damage;
  std::vector<std::uint32_t> members;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d q = (mesh.positions[v] - origin) / cell;
    const auto index = [&](double c) {
      return static_cast<std::uint64_t>(std::max(0.0, std::floor(c))) & 0x1FFFFF;  // 21 bits
    };
    const CellKey key{index(q.x()) << 42 | index(q.y()) << 21 | index(q.z())};
    auto [it, inserted] =
        cluster_of_cell.try_emplace(key, static_cast<std::uint32_t>(sum_position.size()));
    if (inserted) {
      sum_position.emplace_back(Eigen::Vector3d::Zero());
      sum_color.push_back({0, 0, 0});
      sum_damage.push_back(0);
      members.push_back(0);
    }
    const std::uint32_t c = it->second;
    cluster_of_vertex[v] = c;
    sum_position[c] += mesh.positions[v];
    sum_color[c][0] += mesh.colors[v].r;
    sum_color[c][1] += mesh.colors[v].g;
    sum_color[c][2] += mesh.colors[v].b;
    if (with_damage) sum_damage[c] += mesh.damage[v];
    ++members[c];
  }

  // Faces between three different clusters, each once (in its first orientation).
  std::vector<Triangle> faces;
  std::unordered_set<Triangle, FaceKeyHash> seen;
  for (const Triangle& t : mesh.triangles) {
    const Triangle f{cluster_of_vertex[t[0]], cluster_of_vertex[t[1]], cluster_of_vertex[t[2]]};
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    Triangle sorted = f;
    std::sort(sorted.begin(), sorted.end());
    if (seen.insert(sorted).second) faces.push_back(f);
  }

  // Keep only the clusters that faces use, in order of first use.
  constexpr std::uint32_t kUnused = 0xFFFFFFFF;
  std::vector<std::uint32_t> new_index(sum_position.size(), kUnused);
  ColoredMesh out;
  for (Triangle& f : faces) {
    for (std::uint32_t& c : f) {
      if (new_index[c] == kUnused) {
        new_index[c] = static_cast<std::uint32_t>(out.positions.size());
        const double n = members[c];
        out.positions.push_back(sum_position[c] / n);
        const auto channel = [&](int i) {
          return static_cast<std::uint8_t>(
              std::lround(std::clamp(sum_color[c][i] / n, 0.0, 255.0)));
        };
        out.colors.push_back({channel(0), channel(1), channel(2)});
        if (with_damage) out.damage.push_back(static_cast<float>(sum_damage[c] / n));
      }
      c = new_index[c];
    }
  }
  out.triangles = std::move(faces);
  return out;
}

}  // namespace

std::uint8_t SrgbToLinear8(std::uint8_t srgb) {
  const double c = srgb / 255.0;
  const double linear = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  return static_cast<std::uint8_t>(std::lround(linear * 255.0));
}

std::string MeshToGlb(const ColoredMesh& mesh) {
  ValidateMesh(mesh, "GLB export");
  const size_t n = mesh.num_vertices();
  const bool with_damage = !mesh.damage.empty();

  std::array<std::uint8_t, 256> linear{};
  for (int i = 0; i < 256; ++i) linear[i] = SrgbToLinear8(static_cast<std::uint8_t>(i));

  // One buffer: positions, colours, [damage], indices; every part a multiple of 4 bytes.
  std::vector<unsigned char> bytes;
  bytes.reserve(n * (with_damage ? 20 : 16) + mesh.num_triangles() * 12);
  std::vector<double> min(3, std::numeric_limits<double>::infinity());
  std::vector<double> max(3, -std::numeric_limits<double>::infinity());
  for (const Eigen::Vector3d& p : mesh.positions) {
    for (int i = 0; i < 3; ++i) {
      const float f = static_cast<float>(p[i]);
      AppendBytes(bytes, f);
      min[i] = std::min(min[i], static_cast<double>(f));
      max[i] = std::max(max[i], static_cast<double>(f));
    }
  }
  const size_t colors_at = bytes.size();
  for (const Rgb8& c : mesh.colors) {
    for (std::uint8_t channel : {linear[c.r], linear[c.g], linear[c.b], std::uint8_t{255}}) {
      bytes.push_back(channel);
    }
  }
  const size_t damage_at = bytes.size();
  if (with_damage) {
    for (float d : mesh.damage) AppendBytes(bytes, d);
  }
  const size_t indices_at = bytes.size();
  for (const Triangle& t : mesh.triangles) {
    for (std::uint32_t v : t) AppendBytes(bytes, v);
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "jointdq";

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] =
      AddAccessor(model, 0, colors_at, TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_FLOAT,
                  TINYGLTF_TYPE_VEC3, n, false);
  model.accessors.back().minValues = min;
  model.accessors.back().maxValues = max;
  primitive.attributes["COLOR_0"] =
      AddAccessor(model, colors_at, damage_at, TINYGLTF_TARGET_ARRAY_BUFFER,
                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4, n, true);
  if (with_damage) {
    primitive.attributes["_DAMAGE"] =
        AddAccessor(model, damage_at, indices_at, TINYGLTF_TARGET_ARRAY_BUFFER,
                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, n, false);
  }
  primitive.indices = AddAccessor(
      model, indices_at, bytes.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER,
      TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, mesh.num_triangles() * 3, false);

  tinygltf::Material material;
  material.name = "joint";
  material.doubleSided = true;
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  model.materials.push_back(material);
  primitive.material = 0;

  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = "joint";
  gltf_mesh.primitives.push_back(primitive);
  model.meshes.push_back(gltf_mesh);

  tinygltf::Node node;
  node.name = "joint";
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  tinygltf::Buffer buffer;
  buffer.data = std::move(bytes);
  model.buffers.push_back(std::move(buffer));

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw InputError("GLB export: tinygltf could not write the mesh");
  }
  return std::move(out).str();
}

void WriteGlb(const std::filesystem::path& path, const ColoredMesh& mesh) {
  const std::string glb = MeshToGlb(mesh);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(glb.data(), static_cast<std::streamsize>(glb.size()));
  });
}

ColoredMesh SimplifyForViewer(const ColoredMesh& mesh, size_t max_faces) {
  if (max_faces == 0) throw std::invalid_argument("SimplifyForViewer: max_faces must be positive");
  if (mesh.num_triangles() <= max_faces) return mesh;
  ValidateMesh(mesh, "viewer mesh");

  Eigen::Vector3d lo = mesh.positions.front(), hi = lo;
  for (const Eigen::Vector3d& p : mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent = std::max((hi - lo).maxCoeff(), 1e-12);
  double area = 0;
  for (const Triangle& t : mesh.triangles) area += TriangleArea(mesh, t);

  // A clustered surface has about 2 faces per occupied cell. Cells stay under 2^21 per axis.
  double cell =
      std::sqrt(2.0 * std::max(area, extent * extent * 1e-6) / static_cast<double>(max_faces));
  cell = std::max(cell, extent / double(1 << 20));
  for (int attempt = 0; attempt < 60; ++attempt) {
    ColoredMesh out = Cluster(mesh, lo, cell);
    if (out.num_triangles() <= max_faces) return out;
    const double ratio = static_cast<double>(out.num_triangles()) / static_cast<double>(max_faces);
    cell *= std::max(1.05, std::sqrt(ratio));
  }
  return Cluster(mesh, lo, 2 * extent + 1);  // one cell: no faces left
}

}  // namespace jointdq::report

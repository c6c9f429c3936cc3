#include "report/glb.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "core/error.h"
#include "testing/analytic_meshes.h"

namespace jointdq::report {
namespace {

using testing::kDamageRed;
using testing::MakeGrid;
using testing::Rectangle;

tinygltf::Model ParseGlb(const std::string& glb) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                              reinterpret_cast<const unsigned char*>(glb.data()),
                                              static_cast<unsigned>(glb.size()));
  EXPECT_TRUE(ok) << err;
  EXPECT_TRUE(warn.empty()) << warn;
  return model;
}

// Element i of `accessor` as T (tightly packed or strided).
template <typename T>
T Element(const tinygltf::Model& model, int accessor_index, size_t i, size_t component) {
  const tinygltf::Accessor& a = model.accessors.at(accessor_index);
  const tinygltf::BufferView& view = model.bufferViews.at(a.bufferView);
  const int stride = a.ByteStride(view);
  const unsigned char* p = model.buffers.at(view.buffer).data.data() + view.byteOffset +
                           a.byteOffset + i * stride + component * sizeof(T);
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

ColoredMesh Slab() {
  ColoredMesh mesh = MakeGrid(20, 10, 2.5, {-25.0, -12.5}, Rectangle(-5, 5, -5, 5, kDamageRed));
  // Some height and colour variety.
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    mesh.positions[v].z() = 0.1 * static_cast<double>(v % 7);
    if (v % 5 == 0) mesh.colors[v] = {static_cast<std::uint8_t>(v % 256), 40, 200};
  }
  return mesh;
}

TEST(Glb, RoundTripKeepsCountsPositionsAndColours) {
  const ColoredMesh mesh = Slab();
  const tinygltf::Model model = ParseGlb(MeshToGlb(mesh));
  ASSERT_EQ(model.meshes.size(), 1u);
  ASSERT_EQ(model.nodes.size(), 1u);
  ASSERT_EQ(model.meshes[0].primitives.size(), 1u);
  const tinygltf::Primitive& prim = model.meshes[0].primitives[0];
  EXPECT_EQ(prim.mode, TINYGLTF_MODE_TRIANGLES);
  EXPECT_EQ(prim.attributes.count("_DAMAGE"), 0u);

  const int pos = prim.attributes.at("POSITION");
  const int col = prim.attributes.at("COLOR_0");
  ASSERT_EQ(model.accessors[pos].count, mesh.num_vertices());
  EXPECT_EQ(model.accessors[pos].componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(model.accessors[col].componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE);
  EXPECT_TRUE(model.accessors[col].normalized);
  ASSERT_EQ(model.accessors[prim.indices].count, 3 * mesh.num_triangles());
  EXPECT_EQ(model.accessors[prim.indices].componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  EXPECT_NEAR(model.accessors[pos].minValues[0], -25.0, 1e-6);
  EXPECT_NEAR(model.accessors[pos].maxValues[1], 12.5, 1e-6);

  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(Element<float>(model, pos, v, k), static_cast<float>(mesh.positions[v][k]));
    }
    const Rgb8 c = mesh.colors[v];
    EXPECT_EQ(Element<std::uint8_t>(model, col, v, 0), SrgbToLinear8(c.r));
    EXPECT_EQ(Element<std::uint8_t>(model, col, v, 1), SrgbToLinear8(c.g));
    EXPECT_EQ(Element<std::uint8_t>(model, col, v, 2), SrgbToLinear8(c.b));
  }
  for (size_t f = 0; f < mesh.num_triangles(); ++f) {
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(Element<std::uint32_t>(model, prim.indices, 3 * f + k, 0), mesh.triangles[f][k]);
    }
  }
}

TEST(Glb, LinearColoursKeepPureRedAndGreen) {
  EXPECT_EQ(SrgbToLinear8(0), 0);
  EXPECT_EQ(SrgbToLinear8(255), 255);
  EXPECT_EQ(SrgbToLinear8(188), 128);  // sRGB 188 is about half the linear intensity
  for (int i = 1; i < 256; ++i) EXPECT_LE(SrgbToLinear8(i - 1), SrgbToLinear8(i));
}

TEST(Glb, DamageIsAnExtraAttribute) {
  ColoredMesh mesh = Slab();
  mesh.damage.assign(mesh.num_vertices(), 0.25f);
  mesh.damage[3] = 1.0f;
  const tinygltf::Model model = ParseGlb(MeshToGlb(mesh));
  const int damage = model.meshes[0].primitives[0].attributes.at("_DAMAGE");
  EXPECT_FLOAT_EQ(Element<float>(model, damage, 0, 0), 0.25f);
  EXPECT_FLOAT_EQ(Element<float>(model, damage, 3, 0), 1.0f);
}

TEST(Glb, EmptyMeshIsAnInputError) { EXPECT_THROW((void)MeshToGlb(ColoredMesh{}), InputError); }

TEST(Glb, WriteGlbWritesTheBytes) {
  const auto path = std::filesystem::temp_directory_path() / "jointdq_glb_test.glb";
  const ColoredMesh mesh = Slab();
  WriteGlb(path, mesh);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(bytes, MeshToGlb(mesh));
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  std::filesystem::remove(path);
}

struct Box {
  Eigen::Vector3d lo, hi;
};
Box BoundingBox(const ColoredMesh& mesh) {
  Box b{mesh.positions.front(), mesh.positions.front()};
  for (const auto& p : mesh.positions) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

TEST(SimplifyForViewer, SmallMeshIsUnchanged) {
  const ColoredMesh mesh = Slab();
  const ColoredMesh out = SimplifyForViewer(mesh, mesh.num_triangles());
  EXPECT_EQ(out.positions, mesh.positions);
  EXPECT_EQ(out.triangles, mesh.triangles);
}

TEST(SimplifyForViewer, StaysWithinTheFaceBudgetAndKeepsTheBox) {
  // 300 x 100 mm slab at 1 mm: 60,000 faces.
  const ColoredMesh mesh =
      MakeGrid(300, 100, 1.0, {0.0, 0.0}, Rectangle(100, 150, 20, 60, kDamageRed));
  const Box box = BoundingBox(mesh);
  for (size_t budget : {20'000u, 5'000u, 600u}) {
    SCOPED_TRACE(budget);
    const ColoredMesh out = SimplifyForViewer(mesh, budget);
    EXPECT_LE(out.num_triangles(), budget);
    EXPECT_GE(out.num_triangles(), budget / 4);  // not far below the budget either
    ValidateMesh(out, "simplified");
    // A cell is about sqrt(2 * area / faces); the box shrinks by less than one cell per side.
    const double cell = std::sqrt(2.0 * 300 * 100 / static_cast<double>(budget)) * 2;
    const Box b = BoundingBox(out);
    EXPECT_NEAR(b.lo.x(), box.lo.x(), cell);
    EXPECT_NEAR(b.lo.y(), box.lo.y(), cell);
    EXPECT_NEAR(b.hi.x(), box.hi.x(), cell);
    EXPECT_NEAR(b.hi.y(), box.hi.y(), cell);
    // The red patch keeps its colour: some vertex in its middle is still pure red.
    bool red_inside = false;
    for (size_t v = 0; v < out.num_vertices(); ++v) {
      const auto& p = out.positions[v];
      if (p.x() > 110 && p.x() < 140 && p.y() > 30 && p.y() < 50 && out.colors[v] == kDamageRed)
        red_inside = true;
    }
    EXPECT_TRUE(red_inside);
    // No degenerate or repeated faces.
    std::set<std::array<std::uint32_t, 3>> seen;
    for (Triangle t : out.triangles) {
      EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
      std::sort(t.begin(), t.end());
      EXPECT_TRUE(seen.insert(t).second);
    }
  }
}

TEST(SimplifyForViewer, AveragesDamage) {
  ColoredMesh mesh = MakeGrid(100, 100, 1.0, {0.0, 0.0}, Rectangle(0, 0, 0, 0, kDamageRed));
  mesh.damage.assign(mesh.num_vertices(), 0.5f);
  const ColoredMesh out = SimplifyForViewer(mesh, 1000);
  ASSERT_EQ(out.damage.size(), out.num_vertices());
  for (float d : out.damage) EXPECT_FLOAT_EQ(d, 0.5f);
}

}  // namespace
}  // namespace jointdq::report

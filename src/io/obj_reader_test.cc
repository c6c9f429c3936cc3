#include "io/obj_reader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path FreshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("jointdq_obj_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

double TotalArea(const ColoredMesh& m) {
  double a = 0;
  for (const Triangle& t : m.triangles) a += TriangleArea(m, t);
  return a;
}

TEST(ObjReader, VertexColoursInZeroToOne) {
  auto dir = FreshDir("vc");
  WriteText(dir / "m.obj",
            "# quad\nv 0 0 0 1 0 0\nv 2 0 0 1 0 0\nv 2 2 0 0.5 0.5 0.5\nv 0 2 0 0.5 0.5 0.5\n"
            "f 1 2 3 4\n");
  const ColoredMesh m = ReadObj(dir / "m.obj");
  ASSERT_EQ(m.num_triangles(), 2u);
  EXPECT_DOUBLE_EQ(TotalArea(m), 4.0);
  EXPECT_EQ(m.colors[0], (Rgb8{255, 0, 0}));
  EXPECT_EQ(m.colors[2], (Rgb8{128, 128, 128}));
}

TEST(ObjReader, VertexColoursInZeroTo255) {
  auto dir = FreshDir("vc255");
  WriteText(dir / "m.obj", "v 0 0 0 255 0 0\nv 1 0 0 240 10 10\nv 0 1 0 30 30 30\nf 1 2 3\n");
  const ColoredMesh m = ReadObj(dir / "m.obj");
  EXPECT_EQ(m.colors[1], (Rgb8{240, 10, 10}));
}

// A 2 x 1 strip: the left square's corners sample the red half of the texture, the right
// square's corners the grey half. The middle vertices have two UVs and are split.
TEST(ObjReader, TextureSampledAtEachCornerUv) {
  auto dir = FreshDir("tex");
  cv::Mat texture(8, 16, CV_8UC3, cv::Scalar(150, 150, 150));  // BGR grey
  texture(cv::Rect(0, 0, 8, 8)).setTo(cv::Scalar(0, 0, 255));  // left half red
  ASSERT_TRUE(cv::imwrite((dir / "tex.png").string(), texture));
  WriteText(dir / "m.mtl", "newmtl concrete\nKd 1 1 1\nmap_Kd tex.png\n");
  WriteText(dir / "m.obj",
            "mtllib m.mtl\n"
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n"
            // UVs inside the red half (u < 0.5) and inside the grey half (u > 0.5)
            "vt 0.05 0.1\nvt 0.45 0.1\nvt 0.45 0.9\nvt 0.05 0.9\n"
            "vt 0.55 0.1\nvt 0.95 0.1\nvt 0.95 0.9\nvt 0.55 0.9\n"
            "usemtl concrete\n"
            "f 1/1 2/2 5/3 4/4\n"
            "f 2/5 3/6 6/7 5/8\n");
  const ColoredMesh m = ReadObj(dir / "m.obj");
  ASSERT_EQ(m.num_triangles(), 4u);
  EXPECT_EQ(m.num_vertices(), 8u);  // vertices 2 and 5 are split by their two UVs
  for (int f = 0; f < 2; ++f) {
    for (std::uint32_t v : m.triangles[f]) EXPECT_EQ(m.colors[v], (Rgb8{255, 0, 0}));
  }
  for (int f = 2; f < 4; ++f) {
    for (std::uint32_t v : m.triangles[f]) EXPECT_EQ(m.colors[v], (Rgb8{150, 150, 150}));
  }
}

// Found by fuzz/obj_fuzz: a texture coordinate of nan was cast to int (undefined behaviour).
TEST(ObjReader, NonFiniteTextureCoordinatesSampleTheCorner) {
  auto dir = FreshDir("nanuv");
  ASSERT_TRUE(
      cv::imwrite((dir / "tex.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 255))));
  WriteText(dir / "m.mtl", "newmtl c\nmap_Kd tex.png\n");
  WriteText(dir / "m.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt nan nan\nvt inf -inf\nvt 0.5 0.5\n"
            "usemtl c\nf 1/1 2/2 3/3\n");
  const ColoredMesh m = ReadObj(dir / "m.obj");
  ASSERT_EQ(m.num_triangles(), 1u);
  for (std::uint32_t v : m.triangles[0]) EXPECT_EQ(m.colors[v], (Rgb8{255, 0, 0}));
}

TEST(ObjReader, MissingTextureNamesTheTexture) {
  auto dir = FreshDir("notex");
  WriteText(dir / "m.mtl", "newmtl c\nmap_Kd missing.png\n");
  WriteText(dir / "m.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
            "usemtl c\nf 1/1 2/2 3/3\n");
  try {
    (void)ReadObj(dir / "m.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos);
  }
}

TEST(ObjReader, NoColoursIsAnError) {
  auto dir = FreshDir("nocolor");
  WriteText(dir / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  try {
    (void)ReadObj(dir / "m.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no vertex colours"), std::string::npos);
  }
}

TEST(ObjReader, IndexOutOfRange) {
  auto dir = FreshDir("range");
  WriteText(dir / "m.obj", "v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nf 1 2 7\n");
  try {
    (void)ReadObj(dir / "m.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("refers to vertex"), std::string::npos);
  }
}

}  // namespace
}  // namespace jointdq

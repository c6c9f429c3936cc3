#include "io/ply_reader.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "core/error.h"
#include "io/ply_writer.h"

namespace jointdq {
namespace {

// A unit square (two triangles after fan triangulation of one quad), one red vertex.
const char* kAsciiQuad =
    "ply\n"
    "format ascii 1.0\n"
    "comment made by hand\n"
    "element vertex 4\n"
    "property float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    "element face 1\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0 255 0 0\n"
    "1 0 0 10 20 30\n"
    "1 1 0 10 20 30\n"
    "0 1 0 10 20 30\n"
    "4 0 1 2 3\n";

std::string WithFormatLine(std::string text, const std::string& format) {
  const std::string old = "format ascii 1.0";
  text.replace(text.find(old), old.size(), format);
  return text;
}

template <typename T>
void Put(std::string& s, T v, bool big_endian) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof(T));
  s.append(raw, sizeof(T));
}

// The same quad in binary, with double positions, float colours and a trailing extra element.
std::string BinaryQuad(bool big_endian) {
  std::string s = std::string("ply\nformat ") +
                  (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\n"
                  "element vertex 4\n"
                  "property double x\nproperty double y\nproperty double z\n"
                  "property float nx\n"
                  "property float red\nproperty float green\nproperty float blue\n"
                  "element face 1\n"
                  "property list uchar uint vertex_indices\n"
                  "property uchar flags\n"
                  "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
                  "end_header\n";
  const double xy[4][2] = {{0, 0}, {2, 0}, {2, 3}, {0, 3}};
  for (int i = 0; i < 4; ++i) {
    Put(s, xy[i][0], big_endian);
    Put(s, xy[i][1], big_endian);
    Put(s, 0.5, big_endian);
    Put(s, 0.0f, big_endian);
    Put(s, i == 0 ? 1.0f : 0.2f, big_endian);
    Put(s, 0.0f, big_endian);
    Put(s, 0.0f, big_endian);
  }
  Put(s, static_cast<std::uint8_t>(4), big_endian);
  for (std::uint32_t v = 0; v < 4; ++v) Put(s, v, big_endian);
  Put(s, static_cast<std::uint8_t>(7), big_endian);
  Put(s, 0, big_endian);
  Put(s, 1, big_endian);
  return s;
}

std::string ErrorOf(const std::string& bytes) {
  try {
    (void)ParsePly(bytes, "test.ply");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PlyReader, AsciiQuadIsFanTriangulated) {
  const ColoredMesh m = ParsePly(kAsciiQuad, "quad.ply");
  ASSERT_EQ(m.num_vertices(), 4u);
  ASSERT_EQ(m.num_triangles(), 2u);
  EXPECT_EQ(m.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Triangle{0, 2, 3}));
  EXPECT_EQ(m.colors[0], (Rgb8{255, 0, 0}));
  EXPECT_EQ(m.colors[1], (Rgb8{10, 20, 30}));
  EXPECT_DOUBLE_EQ(TriangleArea(m, m.triangles[0]) + TriangleArea(m, m.triangles[1]), 1.0);
}

TEST(PlyReader, CrlfLineEndings) {
  std::string text;
  for (const char* c = kAsciiQuad; *c; ++c) {
    if (*c == '\n') text.push_back('\r');
    text.push_back(*c);
  }
  EXPECT_EQ(ParsePly(text, "crlf.ply").num_triangles(), 2u);
}

TEST(PlyReader, BinaryLittleAndBigEndianAgree) {
  for (bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const ColoredMesh m = ParsePly(BinaryQuad(big), "quad.ply");
    ASSERT_EQ(m.num_vertices(), 4u);
    ASSERT_EQ(m.num_triangles(), 2u);
    EXPECT_EQ(m.positions[2], Eigen::Vector3d(2, 3, 0.5));
    EXPECT_EQ(m.colors[0], (Rgb8{255, 0, 0}));  // float 1.0 -> 255
    EXPECT_EQ(m.colors[1], (Rgb8{51, 0, 0}));   // float 0.2 -> 51
  }
}

TEST(PlyReader, FloatColoursAbove1AreTakenAs0To255) {
  std::string text = kAsciiQuad;
  for (const char* c : {"red", "green", "blue"}) {
    const std::string from = std::string("property uchar ") + c;
    text.replace(text.find(from), from.size(), std::string("property float ") + c);
  }
  const ColoredMesh m = ParsePly(text, "f.ply");
  EXPECT_EQ(m.colors[0], (Rgb8{255, 0, 0}));
  EXPECT_EQ(m.colors[3], (Rgb8{10, 20, 30}));
}

TEST(PlyReader, ReadsDamageProperty) {
  ColoredMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.colors = {{255, 0, 0}, {0, 0, 0}, {1, 2, 3}};
  m.damage = {0.25f, 1.0f, 0.0f};
  m.triangles = {{0, 1, 2}};
  std::ostringstream out;
  WritePly(out, m);
  const ColoredMesh back = ParsePly(out.str(), "d.ply");
  EXPECT_EQ(back.damage, m.damage);
  EXPECT_EQ(back.colors, m.colors);
}

TEST(PlyReader, DegenerateFacesAreDropped) {
  std::string text = kAsciiQuad;
  text.replace(text.find("element face 1"), 14, "element face 2");
  text += "2 0 1\n";
  EXPECT_EQ(ParsePly(text, "deg.ply").num_triangles(), 2u);
}

TEST(PlyReader, NotAPlyFile) {
  EXPECT_NE(ErrorOf("solid cube\nfacet normal 0 0 1\n").find("not a PLY file"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("not a PLY file"), std::string::npos);
}

TEST(PlyReader, MalformedHeader) {
  EXPECT_NE(ErrorOf("ply\nformat ascii 1.0\nelement vertex 3\n").find("end_header"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(WithFormatLine(kAsciiQuad, "format binary_middle_endian 1.0")).find("unknown format"),
      std::string::npos);
  std::string bad_type = kAsciiQuad;
  bad_type.replace(bad_type.find("property float x"), 16, "property quad x");
  EXPECT_NE(ErrorOf(bad_type).find("unknown property type"), std::string::npos);
  std::string bad_count = kAsciiQuad;
  bad_count.replace(bad_count.find("element vertex 4"), 16, "element vertex -4");
  EXPECT_NE(ErrorOf(bad_count).find("not a non-negative integer"), std::string::npos);
}

TEST(PlyReader, TruncatedBodies) {
  const std::string ascii = kAsciiQuad;
  EXPECT_NE(ErrorOf(ascii.substr(0, ascii.size() - 4)).find("truncated"), std::string::npos);
  for (bool big : {false, true}) {
    const std::string binary = BinaryQuad(big);
    for (size_t cut : {size_t{1}, size_t{9}, size_t{30}, size_t{150}}) {
      SCOPED_TRACE(cut);
      EXPECT_NE(ErrorOf(binary.substr(0, binary.size() - cut)).find("test.ply: "),
                std::string::npos);
    }
  }
}

TEST(PlyReader, HugeDeclaredCountFailsFastWithoutAllocating) {
  std::string text = kAsciiQuad;
  text.replace(text.find("element face 1"), 14, "element face 4000000000");
  EXPECT_NE(ErrorOf(text).find("too short"), std::string::npos);
}

TEST(PlyReader, IndexOutOfRange) {
  std::string text = kAsciiQuad;
  text.replace(text.find("4 0 1 2 3"), 9, "4 0 1 2 9");
  EXPECT_NE(ErrorOf(text).find("out of range"), std::string::npos);
  text = kAsciiQuad;
  text.replace(text.find("4 0 1 2 3"), 9, "4 0 1 2 -1");
  EXPECT_NE(ErrorOf(text).find("out of range"), std::string::npos);
}

TEST(PlyReader, GarbageNumber) {
  std::string text = kAsciiQuad;
  text.replace(text.find("1 1 0 10"), 8, "1 x 0 10");
  EXPECT_NE(ErrorOf(text).find("expected a number but found 'x'"), std::string::npos);
}

TEST(PlyReader, MissingColoursAndFaces) {
  const std::string no_colors =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_NE(ErrorOf(no_colors).find("no vertex colours"), std::string::npos);
  const std::string point_cloud =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n0 0 0 1 2 3\n";
  EXPECT_NE(ErrorOf(point_cloud).find("no faces"), std::string::npos);
}

// Found by fuzz/ply_fuzz: an element with no properties and an enormous count spun for ever, and
// a face element so declared reserved that many triangles. Such elements take no bytes.
TEST(PlyReader, ElementsWithoutPropertiesAreSkipped) {
  for (const char* extra : {"element note 18446744073709551615\n", "element face 4000000000\n"}) {
    std::string text = kAsciiQuad;
    text.insert(text.find("end_header"), extra);
    try {
      const ColoredMesh m = ParsePly(text, "quad.ply");
      EXPECT_EQ(m.num_vertices(), 4u) << extra;
    } catch (const InputError& e) {
      ADD_FAILURE() << extra << ": " << e.what();
    }
  }
}

// A header declaring 2^31 vertices on a file of a few hundred bytes is refused before anything
// that size is allocated (docs/reliability.md, "Resource limits").
TEST(PlyReader, AbsurdCountsAreRefusedBeforeAllocation) {
  std::string text = kAsciiQuad;
  text.replace(text.find("element vertex 4"), 16, "element vertex 2147483648");
  EXPECT_NE(ErrorOf(text).find("declares 2147483648 vertex entries but the file is too short"),
            std::string::npos)
      << ErrorOf(text);
  std::string binary = BinaryQuad(false);
  binary.replace(binary.find("element face 1"), 14, "element face 4294967295");
  EXPECT_NE(ErrorOf(binary).find("too short"), std::string::npos) << ErrorOf(binary);
}

// Random corruption of valid files must give an InputError or a valid mesh, never a crash.
TEST(PlyReader, CorruptedFilesNeverCrash) {
  std::mt19937 rng(7);
  const std::string originals[] = {kAsciiQuad, BinaryQuad(false), BinaryQuad(true)};
  for (const std::string& original : originals) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = original;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) bytes[rng() % bytes.size()] = static_cast<char>(rng());
      if (rng() % 3 == 0) bytes.resize(rng() % bytes.size());
      try {
        const ColoredMesh m = ParsePly(bytes, "fuzz.ply");
        for (const Triangle& t : m.triangles) {
          for (std::uint32_t v : t) ASSERT_LT(v, m.num_vertices());
        }
      } catch (const InputError&) {
      }
    }
  }
}

}  // namespace
}  // namespace jointdq

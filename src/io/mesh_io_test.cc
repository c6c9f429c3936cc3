#include "io/mesh_io.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path TempFile(const std::string& name, const std::string& text) {
  auto dir = std::filesystem::temp_directory_path() / "jointdq_mesh_io_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << text;
  return dir / name;
}

std::string ErrorReading(const std::filesystem::path& p) {
  try {
    (void)ReadMesh(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kHeader =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n";

TEST(MeshIo, MissingFileAndFolder) {
  const auto missing = std::filesystem::temp_directory_path() / "jointdq_no_such_mesh.ply";
  EXPECT_EQ(ErrorReading(missing), missing.string() + ": no such file");
  EXPECT_NE(ErrorReading(std::filesystem::temp_directory_path()).find("is a folder"),
            std::string::npos);
}

TEST(MeshIo, UnsupportedExtension) {
  EXPECT_NE(ErrorReading(TempFile("m.stl", "solid")).find("unsupported mesh format '.stl'"),
            std::string::npos);
}

TEST(MeshIo, NanCoordinateIsRejected) {
  const auto p = TempFile("nan.ply", std::string(kHeader) +
                                         "element face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0 1 2 3\nnan 0 0 1 2 3\n0 1 0 1 2 3\n"
                                         "3 0 1 2\n");
  EXPECT_NE(ErrorReading(p).find("vertex 1 has a non-finite coordinate"), std::string::npos);
}

TEST(MeshIo, ZeroFacesIsRejected) {
  const auto p = TempFile("zero.ply", std::string(kHeader) +
                                          "element face 0\nproperty list uchar int vertex_indices\n"
                                          "end_header\n0 0 0 1 2 3\n1 0 0 1 2 3\n0 1 0 1 2 3\n");
  EXPECT_NE(ErrorReading(p).find("no faces"), std::string::npos);
}

TEST(MeshIo, WriteThenReadPly) {
  ColoredMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.colors = {{255, 0, 0}, {255, 0, 0}, {255, 0, 0}};
  m.triangles = {{0, 1, 2}};
  const auto p = std::filesystem::temp_directory_path() / "jointdq_mesh_io_test" / "w.ply";
  std::filesystem::create_directories(p.parent_path());
  WriteMesh(p, m);
  EXPECT_EQ(ReadMesh(p).triangles, m.triangles);
  EXPECT_THROW(WriteMesh(p.parent_path() / "w.obj", m), InputError);
}

}  // namespace
}  // namespace jointdq

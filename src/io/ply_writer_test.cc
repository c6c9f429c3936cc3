#include "io/ply_writer.h"

#include <gtest/gtest.h>

#include <sstream>

#include "io/ply_reader.h"

namespace jointdq {
namespace {

TEST(PlyWriter, RoundTripsPositionsColoursAndFaces) {
  ColoredMesh m;
  m.positions = {{0, 0, 0}, {10.5, 0, 0}, {0, 20.25, -3}, {1, 2, 3}};
  m.colors = {{255, 0, 0}, {1, 2, 3}, {100, 200, 250}, {0, 255, 0}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  std::ostringstream out;
  WritePly(out, m);
  const ColoredMesh back = ParsePly(out.str(), "roundtrip.ply");
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_TRUE(back.damage.empty());
}

}  // namespace
}  // namespace jointdq

#include "testing/analytic_meshes.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "io/ply_writer.h"

namespace jointdq::testing {
namespace {

// The sample mesh that ships in data/sample/ is exactly what MakeSampleJointMesh() writes, so it
// can always be regenerated with `jointdq_make_sample data/sample/joint_sample.ply`.
TEST(SampleMesh, ShippedFileMatchesGenerator) {
  const char* source_dir = std::getenv("JOINTDQ_SOURCE_DIR");
  ASSERT_NE(source_dir, nullptr);
  std::ifstream in(std::filesystem::path(source_dir) / "data/sample/joint_sample.ply",
                   std::ios::binary);
  ASSERT_TRUE(in) << "data/sample/joint_sample.ply is missing";
  std::stringstream shipped;
  shipped << in.rdbuf();
  std::ostringstream generated;
  WritePly(generated, MakeSampleJointMesh());
  EXPECT_TRUE(shipped.str() == generated.str())
      << "regenerate it: build/src/testing/jointdq_make_sample data/sample/joint_sample.ply";
}

TEST(Grid, CountsAndArea) {
  const ColoredMesh m =
      MakeGrid(4, 3, 2.0, {1.0, 1.0}, [](double, double) { return kConcreteGrey; });
  EXPECT_EQ(m.num_vertices(), 20u);
  EXPECT_EQ(m.num_triangles(), 24u);
  double area = 0;
  for (const Triangle& t : m.triangles) area += TriangleArea(m, t);
  EXPECT_DOUBLE_EQ(area, 48.0);
}

}  // namespace
}  // namespace jointdq::testing

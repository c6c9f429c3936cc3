// Writes the sample joint mesh that ships in data/sample/ (see analytic_meshes.h).
// Usage: jointdq_make_sample OUT.ply
#include <cstdio>
#include <exception>

#include "io/ply_writer.h"
#include "testing/analytic_meshes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.ply\n", argv[0]);
    return 2;
  }
  try {
    jointdq::WritePly(argv[1], jointdq::testing::MakeSampleJointMesh());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

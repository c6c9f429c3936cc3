// PLY meshes (ASCII and binary, either byte order): jointdq quantify MESH.ply, report meshes.
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "io/ply_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    (void)jointdq::ParsePly(jointdq::fuzz::AsText(data, size), "fuzz.ply");
  } catch (const jointdq::InputError&) {
  }
  return 0;
}

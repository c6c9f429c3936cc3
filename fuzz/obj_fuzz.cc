// OBJ meshes with their MTL and texture: jointdq quantify MESH.obj. The input holds mesh.obj,
// then mesh.mtl, then texture.png (fuzz_input.h, kPartSeparator).
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "io/obj_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  const auto parts = SplitParts(AsText(data, size), 3);
  WriteScratch("mesh.mtl", parts[1]);
  WriteScratch("texture.png", parts[2]);
  const auto obj = WriteScratch("mesh.obj", parts[0]);
  try {
    (void)jointdq::ReadObj(obj);
  } catch (const jointdq::InputError&) {
  }
  return 0;
}

// The picture header reader (io/image_header.h) that every frame, photo, mask and texture passes
// before it is decoded.
#include <sstream>

#include "fuzz/fuzz_input.h"
#include "io/image_header.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(jointdq::fuzz::AsText(data, size)));
  (void)jointdq::ReadImageHeaderSize(in);
  return 0;
}

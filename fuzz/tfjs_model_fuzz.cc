// TF.js models (jointdq import-weights): the topology and weights manifest, then one shard, as
// model.json + group1-shard1of1.bin, or, when the input starts with "js:", as the bundled
// model.min.js + group1-shard1of1.min.js (base64). Parts separated as in fuzz_input.h.
#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "io/tfjs_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  std::string_view text = AsText(data, size);
  const bool bundled = text.substr(0, 3) == "js:";
  if (bundled) text.remove_prefix(3);
  const auto parts = SplitParts(text, 2);
  const std::filesystem::path dir = ScratchDir() / (bundled ? "js" : "json");
  std::filesystem::create_directories(dir);
  const std::string sub = bundled ? "js/" : "json/";
  const auto topology = WriteScratch(sub + (bundled ? "model.min.js" : "model.json"), parts[0]);
  WriteScratch(sub + (bundled ? "group1-shard1of1.min.js" : "group1-shard1of1.bin"), parts[1]);
  try {
    (void)jointdq::ReadTfjsModel(topology);
  } catch (const jointdq::InputError&) {
  }
  return 0;
}

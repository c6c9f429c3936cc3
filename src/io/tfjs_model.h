// TensorFlow.js model files, read without JavaScript: the two formats TF.js saves (a *layers*
// model, Keras topology; a *graph* model, a TensorFlow GraphDef), each as `model.json` with
// binary shards (`group1-shard1of2.bin`, ...) or as bundled JavaScript modules (`model.min.js`
// wrapping the JSON as an object literal, `group1-shard1of1.min.js` wrapping the shard as a
// base64 string, as npm packages ship them). Weights are dequantised to float32: uint8 and uint16
// affine quantisation (q * scale + min) and float16.
//
// This is how jointdq gets pretrained encoder weights: they ship inside npm packages, the one
// registry reachable besides Debian's (segment/pretrained.h maps them into libtorch).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace jointdq {

struct TfjsTensor {
  std::string name;            // as in the manifest: "block_3_expand/kernel", "Conv1/kernel"
  std::vector<int64_t> shape;  // TensorFlow layout: conv kernels are H x W x in x out
  std::vector<float> values;   // dequantised, row-major
};

struct TfjsModel {
  std::filesystem::path topology_file;  // model.json or model.min.js
  std::string format;                   // "layers-model" | "graph-model"
  nlohmann::json topology;              // "modelTopology" as saved
  std::vector<TfjsTensor> weights;      // in manifest order
  std::uintmax_t weight_bytes = 0;      // bytes read from the shards

  // The tensor called `name`, or nullptr.
  [[nodiscard]] const TfjsTensor* Find(std::string_view name) const;
  // The tensor called `name`; throws InputError naming the topology file when absent.
  [[nodiscard]] const TfjsTensor& At(std::string_view name) const;
};

// Reads a TF.js model from its folder (holding model.json or model.min.js) or from the topology
// file itself; the shards are looked up beside it (NAME, NAME.bin, NAME.min.js). Throws
// InputError naming the file for a missing or truncated file, a shard whose bytes disagree with
// the manifest, an unknown dtype or quantisation, or malformed JSON or JavaScript.
[[nodiscard]] TfjsModel ReadTfjsModel(const std::filesystem::path& path);

// The object literal a bundled module exports (`exports={...}`), as JSON text: unquoted keys
// quoted, `!0`/`!1` as true/false, `void 0` as null, numbers like `.5` and `-.5e-3` made valid.
// `source` names the file in errors. Exposed for tests.
[[nodiscard]] std::string ExportedObjectLiteralToJson(std::string_view js,
                                                      const std::filesystem::path& source);

// Decodes standard base64 (RFC 4648, padding optional). Throws InputError naming `source` for a
// character outside the alphabet.
[[nodiscard]] std::vector<std::uint8_t> DecodeBase64(std::string_view text,
                                                     const std::filesystem::path& source);

// IEEE 754 half precision -> float (subnormals, infinities and NaN included).
[[nodiscard]] float HalfToFloat(std::uint16_t h);

}  // namespace jointdq

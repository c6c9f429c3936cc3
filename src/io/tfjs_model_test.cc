#include "io/tfjs_model.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"

namespace jointdq {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("jointdq_tfjs_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void Write(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string Base64(const std::string& bytes) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += a[v >> 18];
    out += a[(v >> 12) & 63];
    out += a[(v >> 6) & 63];
    out += a[v & 63];
  }
  if (bytes.size() - i == 1) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += std::string{a[v >> 18], a[(v >> 12) & 63], '=', '='};
  } else if (bytes.size() - i == 2) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += std::string{a[v >> 18], a[(v >> 12) & 63], a[(v >> 6) & 63], '='};
  }
  return out;
}

// Three tensors, one per storage: float32 [2] = {1.5, -2}, uint8 [3] with min -1 and scale 0.5
// (q = 0, 2, 255), float16 [2] = {1, -0.5}. 8 + 3 + 4 = 15 bytes.
std::string ShardBytes() {
  std::string b(15, '\0');
  const float f[2] = {1.5f, -2.0f};
  std::memcpy(b.data(), f, 8);
  b[8] = 0;
  b[9] = 2;
  b[10] = static_cast<char>(255);
  const std::uint16_t h[2] = {0x3c00, 0xb800};
  std::memcpy(b.data() + 11, h, 4);
  return b;
}

const char* kManifestJson = R"({"paths": ["group1-shard1of1.bin"], "weights": [
  {"name": "dense/kernel", "shape": [2], "dtype": "float32"},
  {"name": "dense/bias", "shape": [3], "dtype": "float32",
   "quantization": {"min": -1.0, "scale": 0.5, "dtype": "uint8"}},
  {"name": "conv/kernel", "shape": [1, 2], "dtype": "float32",
   "quantization": {"dtype": "float16"}}]})";

fs::path JsonModel(const std::string& name, const std::string& shard) {
  const fs::path dir = FreshDir(name);
  Write(dir / "model.json", std::string(R"({"format": "layers-model", "modelTopology": )") +
                                R"({"model_config": {"config": {"layers": []}}},)" +
                                R"("weightsManifest": [)" + kManifestJson + "]}");
  Write(dir / "group1-shard1of1.bin", shard);
  return dir;
}

void ExpectThreeTensors(const TfjsModel& m) {
  ASSERT_EQ(m.weights.size(), 3u);
  EXPECT_EQ(m.weight_bytes, 15u);
  EXPECT_EQ(m.At("dense/kernel").values, (std::vector<float>{1.5f, -2.0f}));
  EXPECT_EQ(m.At("dense/bias").values, (std::vector<float>{-1.0f, 0.0f, 126.5f}));
  EXPECT_EQ(m.At("conv/kernel").values, (std::vector<float>{1.0f, -0.5f}));
  EXPECT_EQ(m.At("conv/kernel").shape, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(m.Find("nothing"), nullptr);
}

// Found by fuzz/tfjs_model_fuzz: a tensor with a zero in its shape copied from a null pointer.
TEST(TfjsModel, AnEmptyTensorIsReadAsEmpty) {
  const fs::path dir = FreshDir("empty_tensor");
  Write(dir / "model.json",
        R"({"modelTopology": {}, "weightsManifest": [{"paths": ["group1-shard1of1.bin"],
            "weights": [{"name": "none", "shape": [0, 2], "dtype": "float32"}]}]})");
  Write(dir / "group1-shard1of1.bin", "");
  const TfjsModel m = ReadTfjsModel(dir);
  EXPECT_TRUE(m.At("none").values.empty());
  // A size beyond 64 bits (a JSON float to nlohmann; converting it was undefined behaviour).
  Write(dir / "model.json",
        R"({"modelTopology": {}, "weightsManifest": [{"paths": ["group1-shard1of1.bin"],
            "weights": [{"name": "w", "shape": [218446744073709551616], "dtype": "float32"}]}]})");
  EXPECT_THROW((void)ReadTfjsModel(dir), InputError);
}

TEST(TfjsModel, ReadsJsonAndBinaryShardsWithEveryQuantisation) {
  const fs::path dir = JsonModel("json", ShardBytes());
  const TfjsModel m = ReadTfjsModel(dir);
  EXPECT_EQ(m.format, "layers-model");
  EXPECT_EQ(m.topology_file, dir / "model.json");
  ExpectThreeTensors(m);
  EXPECT_THROW((void)m.At("nothing"), InputError);
}

TEST(TfjsModel, ReadsBundledJavaScriptModules) {
  // As npm packages bundle them: the topology as a minified object literal, the shard as base64.
  const fs::path dir = FreshDir("js");
  std::string manifest = kManifestJson;
  manifest.replace(manifest.find("group1-shard1of1.bin"), 20, "group1-shard1of1");
  Write(dir / "model.min.js",
        "!function(e){module.exports=e()}(function(){return function e(a,n,i){}({1:[function(e,a,"
        "n){a.exports={modelTopology:{keras_version:\"2.2.4\",model_config:{class_name:\"Model\","
        "config:{layers:[{name:\"Conv1\",config:{trainable:!1,use_bias:!0,seed:null,x:void 0,"
        "eps:.001,m:-.5e-3,big:1e3,list:[1,-2,3.25],s:'it\\'s \\x41'}}]}}},weightsManifest:[" +
            manifest + "]}},{}]},{},[1])(1)});");
  Write(dir / "group1-shard1of1.min.js",
        "!function(e){module.exports=e()}(function(){return function e(h,n,d){}({1:[function(e,"
        "h,n){h.exports=\"" +
            Base64(ShardBytes()) + "\"},{}]},{},[1])(1)});");
  const TfjsModel m = ReadTfjsModel(dir);
  ExpectThreeTensors(m);
  EXPECT_EQ(m.format, "layers-model");
  const nlohmann::json& cfg = m.topology["model_config"]["config"]["layers"][0]["config"];
  EXPECT_EQ(cfg["trainable"], false);
  EXPECT_EQ(cfg["use_bias"], true);
  EXPECT_TRUE(cfg["seed"].is_null());
  EXPECT_TRUE(cfg["x"].is_null());
  EXPECT_DOUBLE_EQ(cfg["eps"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(cfg["m"].get<double>(), -0.0005);
  EXPECT_DOUBLE_EQ(cfg["big"].get<double>(), 1000);
  EXPECT_EQ(cfg["list"], nlohmann::json::parse("[1, -2, 3.25]"));
  EXPECT_EQ(cfg["s"], "it's A");
}

TEST(TfjsModel, GraphModelsAreRecognised) {
  const fs::path dir = FreshDir("graph");
  Write(dir / "model.json", std::string(R"({"modelTopology": {"node": []}, "weightsManifest": [)") +
                                kManifestJson + "]}");
  Write(dir / "group1-shard1of1.bin", ShardBytes());
  const TfjsModel m = ReadTfjsModel(dir / "model.json");
  EXPECT_EQ(m.format, "graph-model");
  ExpectThreeTensors(m);
}

// Each bad input is refused with one line naming the file.
void ExpectRefused(const fs::path& path, const std::string& file, const std::string& words) {
  try {
    (void)ReadTfjsModel(path);
    FAIL() << "accepted: " << words;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find(words), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(TfjsModel, RefusesBadInputNamingTheFile) {
  ExpectRefused(FreshDir("empty"), "jointdq_tfjs_empty", "no model.json or model.min.js");
  ExpectRefused(JsonModel("short", ShardBytes().substr(0, 12)), "group1-shard1of1.bin",
                "truncated");
  ExpectRefused(JsonModel("long", ShardBytes() + "xx"), "group1-shard1of1.bin",
                "the shards hold 17 bytes but the manifest describes 15");
  {
    const fs::path dir = JsonModel("noshard", ShardBytes());
    fs::remove(dir / "group1-shard1of1.bin");
    ExpectRefused(dir, "group1-shard1of1.bin", "missing weights shard");
  }
  {
    const fs::path dir = JsonModel("badjson", ShardBytes());
    Write(dir / "model.json", "{\"modelTopology\": {");
    ExpectRefused(dir, "model.json", "malformed model JSON");
  }
  {
    const fs::path dir = JsonModel("dtype", ShardBytes());
    std::string text =
        std::string(R"({"modelTopology": {}, "weightsManifest": [)") + kManifestJson + "]}";
    text.replace(text.find("\"uint8\""), 7, "\"uint4\"");
    Write(dir / "model.json", text);
    ExpectRefused(dir, "model.json", "unknown quantisation dtype 'uint4'");
  }
  {
    const fs::path dir = JsonModel("escape", ShardBytes());
    std::string text =
        std::string(R"({"modelTopology": {}, "weightsManifest": [)") + kManifestJson + "]}";
    text.replace(text.find("group1-shard1of1.bin"), 20, "../../etc/passwd");
    Write(dir / "model.json", text);
    ExpectRefused(dir, "model.json", "leaves the model's folder");
  }
  {
    const fs::path dir = FreshDir("code");
    Write(dir / "model.min.js", "a.exports={modelTopology:alert(1)}");
    ExpectRefused(dir, "model.min.js", "holds code ('alert')");
  }
  {
    const fs::path dir = FreshDir("cut");
    Write(dir / "model.min.js", "a.exports={modelTopology:{layers:[1,2");
    ExpectRefused(dir, "model.min.js", "truncated");
  }
  {
    const fs::path dir = JsonModel("b64", ShardBytes());
    std::string text =
        std::string(R"({"modelTopology": {}, "weightsManifest": [)") + kManifestJson + "]}";
    text.replace(text.find("group1-shard1of1.bin"), 20, "group1-shard1of1");
    Write(dir / "model.json", text);
    fs::remove(dir / "group1-shard1of1.bin");
    Write(dir / "group1-shard1of1.min.js", "h.exports=\"AAAA*AAA\"");
    ExpectRefused(dir, "group1-shard1of1.min.js", "not base64");
  }
}

TEST(TfjsModel, HalfPrecisionAndBase64) {
  EXPECT_EQ(HalfToFloat(0x0000), 0.0f);
  EXPECT_EQ(HalfToFloat(0x3c00), 1.0f);
  EXPECT_EQ(HalfToFloat(0xc000), -2.0f);
  EXPECT_EQ(HalfToFloat(0x7bff), 65504.0f);
  EXPECT_EQ(HalfToFloat(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
  EXPECT_TRUE(std::isinf(HalfToFloat(0x7c00)));
  EXPECT_TRUE(std::isnan(HalfToFloat(0x7e00)));
  const std::vector<std::uint8_t> hello = DecodeBase64("aGVsbG8=", "x");
  EXPECT_EQ(std::string(hello.begin(), hello.end()), "hello");
  EXPECT_EQ(DecodeBase64("aGk", "x").size(), 2u);
  EXPECT_THROW((void)DecodeBase64("aG=k", "x"), InputError);
}

}  // namespace
}  // namespace jointdq

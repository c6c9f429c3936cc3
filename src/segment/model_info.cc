#include "segment/model_info.h"

#include "core/bounded_json.h"
#include "core/error.h"

namespace jointdq::segment {
namespace {

constexpr const char* kFormat = "jointdq.segmenter/1";
constexpr size_t kMaxAlsoWorkingSizes = 4;  // each is one more pass of the network per frame

}  // namespace

void NetworkConfig::Check() const {
  if (encoder != "resnet18" && encoder != "resnet34" && encoder != "resnet50" &&
      encoder != "resnet101" && encoder != "mobilenetv2" && encoder != "mobilenetv3") {
    throw InputError(
        "unknown encoder '" + encoder +
        "' (expected resnet18, resnet34, resnet50, resnet101, mobilenetv2 or mobilenetv3)");
  }
  if (base_width < 8 || base_width > 256) throw InputError("base width must be 8 to 256");
  if (fpn_channels < 8 || fpn_channels > 512) throw InputError("FPN channels must be 8 to 512");
  if (head_stride != 2 && head_stride != 4) throw InputError("head stride must be 2 or 4");
}

nlohmann::json ToJson(const ModelInfo& info) {
  nlohmann::json j = {{"format", kFormat},
                      {"encoder", info.network.encoder},
                      {"base_width", info.network.base_width},
                      {"fpn_channels", info.network.fpn_channels},
                      {"head_stride", info.network.head_stride},
                      {"working_size", info.working_size},
                      {"probability_threshold", info.probability_threshold},
                      {"training", info.training},
                      {"pretrained", info.pretrained}};
  // Written only when set, so files of one-pass models stay as they were.
  if (!info.also_working_sizes.empty()) j["also_working_sizes"] = info.also_working_sizes;
  return j;
}

ModelInfo ModelInfoFromJson(const nlohmann::json& j, const std::filesystem::path& source) {
  ModelInfo info;
  try {
    if (JsonStringOr(j, "format", "") != kFormat) {
      throw FileError(source, "unsupported model format '" + JsonStringOr(j, "format", "") + "'");
    }
    info.network.encoder = j.at("encoder").get<std::string>();
    info.network.base_width = JsonInteger(j.at("base_width"));
    info.network.fpn_channels = JsonInteger(j.at("fpn_channels"));
    info.network.head_stride = JsonInteger(j, "head_stride", 4);  // files before the refine decoder
    info.working_size = JsonInteger(j.at("working_size"));
    info.probability_threshold = j.value("probability_threshold", 0.5);
    info.training = j.value("training", nlohmann::json::object());
    info.pretrained = j.value("pretrained", nlohmann::json());
    if (j.contains("also_working_sizes")) {
      const nlohmann::json& sizes = j.at("also_working_sizes");
      if (!sizes.is_array() || sizes.size() > kMaxAlsoWorkingSizes) {
        throw FileError(source, "also_working_sizes must be a list of at most " +
                                    std::to_string(kMaxAlsoWorkingSizes) + " sizes");
      }
      for (const nlohmann::json& size : sizes) info.also_working_sizes.push_back(JsonInteger(size));
    }
  } catch (const nlohmann::json::exception& e) {
    throw FileError(source, std::string("corrupt model description: ") + e.what());
  }
  try {
    info.network.Check();
  } catch (const InputError& e) {
    throw FileError(source, e.what());
  }
  if (info.working_size < 64 || info.working_size > 8192) {
    throw FileError(source, "working size out of range");
  }
  for (const int size : info.also_working_sizes) {
    if (size < 64 || size > 8192) throw FileError(source, "also_working_sizes: size out of range");
  }
  if (!(info.probability_threshold > 0 && info.probability_threshold < 1)) {
    throw FileError(source, "probability threshold out of range (0 to 1, exclusive)");
  }
  return info;
}

ModelInfo ModelInfoFromDescription(std::string_view text, const std::filesystem::path& source) {
  const BoundedJson parsed = ParseBoundedJson(text);
  if (!parsed.ok()) throw FileError(source, "corrupt model description: " + parsed.error);
  return ModelInfoFromJson(parsed.value, source);
}

}  // namespace jointdq::segment

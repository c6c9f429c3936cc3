#include "segment/pretrained.h"

#include <torch/serialize.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/bounded_json.h"
#include "core/error.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kMetaKey = "jointdq_meta";
constexpr const char* kFormat = "jointdq.encoder/1";

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

// Keras layer classes a MobileNetV2 classifier is made of. The backbone's convolutions and batch
// norms are mapped; the rest carry no weights the encoder needs (the classifier head's Dense
// layers are read, not mapped).
const std::set<std::string>& KnownLayerClasses() {
  static const std::set<std::string> known = {
      "InputLayer", "ZeroPadding2D", "Conv2D",  "DepthwiseConv2D",  "BatchNormalization",
      "ReLU",       "Activation",    "Add",     "AveragePooling2D", "GlobalAveragePooling2D",
      "Flatten",    "Dense",         "Dropout", "Reshape"};
  return known;
}

const json& LayerList(const TfjsModel& model) {
  const json& t = model.topology;
  if (t.contains("model_config") && t["model_config"].contains("config") &&
      t["model_config"]["config"].contains("layers")) {
    return t["model_config"]["config"]["layers"];
  }
  if (t.contains("config") && t["config"].contains("layers")) return t["config"]["layers"];
  throw FileError(model.topology_file, "not a Keras model topology (no layer list)");
}

// Copies the TF.js tensor `name` into `target`, converting TensorFlow's layout: conv kernels
// H x W x in x out -> out x in x H x W; depthwise kernels H x W x in x 1 -> in x 1 x H x W.
void CopyInto(const TfjsModel& model, const std::string& name, torch::Tensor target,
              const std::string& kind) {
  const TfjsTensor* t = model.Find(name);
  if (t == nullptr) {
    throw FileError(model.topology_file, "no weight '" + name + "' (the encoder needs it)");
  }
  torch::Tensor v =
      torch::from_blob(const_cast<float*>(t->values.data()), t->shape, torch::kFloat32).clone();
  if (kind == "conv" && v.dim() == 4) {
    v = v.permute({3, 2, 0, 1});
  } else if (kind == "depthwise" && v.dim() == 4) {
    v = v.permute({2, 3, 0, 1});
  }
  if (v.sizes() != target.sizes()) {
    throw FileError(model.topology_file, "weight '" + name + "' has shape " + ShapeText(t->shape) +
                                             ", which does not fit the encoder's " +
                                             ShapeText(target.sizes().vec()));
  }
  torch::NoGradGuard no_grad;
  target.copy_(v.contiguous());
}

// The Keras layer-name prefix of block `b` (keras.applications.MobileNetV2's naming).
std::string KerasBlockPrefix(int b) {
  return b == 0 ? std::string("expanded_conv_") : "block_" + std::to_string(b) + "_";
}

// (jointdq module prefix, Keras conv layer, Keras batch-norm layer, kind, stride) of every
// convolution of the backbone.
struct ConvMapping {
  std::string module, conv, bn, kind;
  int stride;
};

std::vector<ConvMapping> MobileNetV2Mapping() {
  std::vector<ConvMapping> m;
  m.push_back({"stem", "Conv1", "bn_Conv1", "conv", 2});
  const int strides[17] = {1, 2, 1, 2, 1, 1, 2, 1, 1, 1, 1, 1, 1, 2, 1, 1, 1};
  for (int b = 0; b < 17; ++b) {
    const std::string p = KerasBlockPrefix(b);
    const std::string mod = "blocks." + std::to_string(b) + ".";
    if (b > 0) m.push_back({mod + "expand", p + "expand", p + "expand_BN", "conv", 1});
    m.push_back({mod + "depthwise", p + "depthwise", p + "depthwise_BN", "depthwise", strides[b]});
    m.push_back({mod + "project", p + "project", p + "project_BN", "conv", 1});
  }
  m.push_back({"last", "Conv_1", "Conv_1_bn", "conv", 1});
  return m;
}

fs::path FindPackageJson(const fs::path& source) {
  std::error_code ec;
  fs::path dir = fs::weakly_canonical(fs::absolute(source), ec);
  if (ec) return {};
  if (!fs::is_directory(dir, ec)) dir = dir.parent_path();
  for (int up = 0; up < 8 && !dir.empty(); ++up) {
    // The package's own package.json: nested ones (dist/cjs/package.json) carry no name.
    if (fs::is_regular_file(dir / "package.json", ec)) {
      try {
        std::ifstream in(dir / "package.json");
        const BoundedJson p = ParseBoundedJson(in);
        if (p.ok() && p.value.contains("name")) return dir / "package.json";
      } catch (const json::exception&) {
      }
    }
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

json Origin(const TfjsModel& model, const fs::path& source) {
  json origin = {{"format", "TF.js " + model.format},
                 {"weight_bytes", model.weight_bytes},
                 {"architecture", "Keras MobileNetV2, width 1.0 (keras.applications layout)"}};
  // Which backbone layers the source kept frozen (at their ImageNet values, for a classifier
  // fine-tuned on top) and where its own training began.
  int frozen = 0;
  std::string trainable_from;
  try {
    for (const json& layer : LayerList(model)) {
      const json cfg = layer.value("config", json::object());
      if (layer.value("class_name", "") == "InputLayer") continue;
      if (cfg.value("trainable", true)) {
        if (trainable_from.empty()) trainable_from = cfg.value("name", "");
      } else {
        ++frozen;
      }
    }
  } catch (const InputError&) {
  }
  origin["source_frozen_layers"] = frozen;
  origin["source_trainable_from"] = trainable_from;
  const fs::path package = FindPackageJson(source);
  if (package.empty()) {
    origin["package"] = nullptr;
    origin["model"] = model.topology_file.filename().string();
    return origin;
  }
  try {
    std::ifstream in(package);
    BoundedJson parsed = ParseBoundedJson(in);
    if (!parsed.ok()) throw FileError(package, parsed.error);
    const json p = std::move(parsed.value);
    origin["package"] = p.value("name", "");
    origin["version"] = p.value("version", "");
    origin["license"] = p.value("license", "");
    if (p.contains("repository")) {
      origin["repository"] =
          p["repository"].is_object() ? p["repository"].value("url", "") : p["repository"].dump();
    }
  } catch (const json::exception&) {
    origin["package"] = nullptr;
  }
  std::error_code ec;
  origin["model"] =
      fs::relative(fs::weakly_canonical(model.topology_file, ec), package.parent_path(), ec)
          .string();
  return origin;
}

// Graph-model ops the backbone of a TF-slim MobileNetV3 is made of.
const std::set<std::string>& KnownV3Ops() {
  static const std::set<std::string> known = {"Const",
                                              "Identity",
                                              "_FusedConv2D",
                                              "Conv2D",
                                              "FusedDepthwiseConv2dNative",
                                              "DepthwiseConv2dNative",
                                              "Mul",
                                              "Add",
                                              "AddV2",
                                              "Relu",
                                              "Relu6",
                                              "Mean",
                                              "BiasAdd"};
  return known;
}

// The stride a graph node's "strides" attribute gives ([1, s, s, 1]), or 0 when it has none.
int NodeStride(const json& node) {
  if (!node.contains("attr") || !node["attr"].contains("strides")) return 0;
  const json& list = node["attr"]["strides"]["list"];
  if (!list.contains("i") || list["i"].size() != 4) return 0;
  const std::string s = list["i"][1].is_string() ? list["i"][1].get<std::string>()
                                                 : std::to_string(list["i"][1].get<int>());
  return std::atoi(s.c_str());
}

}  // namespace

void LoadSlimMobileNetV3(const TfjsModel& model, MobileNetV3EncoderImpl& encoder) {
  if (model.format != "graph-model") {
    throw FileError(
        model.topology_file,
        "a MobileNetV3 encoder is imported from a TF.js graph model, not a " + model.format);
  }
  // The backbone's name prefix ("tower_0/MobilenetV3/" in the CenterNet detector).
  std::string prefix;
  for (const TfjsTensor& t : model.weights) {
    const std::string stem = "MobilenetV3/Conv/Conv2D_weights";
    if (t.name.size() >= stem.size() &&
        t.name.compare(t.name.size() - stem.size(), stem.size(), stem) == 0) {
      prefix = t.name.substr(0, t.name.size() - stem.size()) + "MobilenetV3/";
    }
  }
  if (prefix.empty()) {
    throw FileError(model.topology_file,
                    "no weight 'MobilenetV3/Conv/Conv2D_weights': not a TF-slim MobileNetV3");
  }
  if (!model.topology.contains("node") || !model.topology["node"].is_array()) {
    throw FileError(model.topology_file, "not a TensorFlow graph (no node list)");
  }
  // Every backbone node must be an op the encoder reproduces; each weight's stride is that of
  // the node it feeds.
  std::map<std::string, int> weight_stride;
  for (const json& node : model.topology["node"]) {
    const std::string name = node.value("name", "");
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string op = node.value("op", "");
    if (KnownV3Ops().count(op) == 0) {
      throw FileError(model.topology_file,
                      "unknown layer '" + name + "' (op " + op + ") in the MobileNetV3 backbone");
    }
    for (const json& input : node.value("input", json::array())) {
      if (input.is_string()) weight_stride[input.get<std::string>()] = NodeStride(node);
    }
  }
  std::map<std::string, torch::Tensor> target;
  for (const auto& item : encoder.named_parameters()) target[item.key()] = item.value();
  auto at = [&](const std::string& key) {
    auto it = target.find(key);
    if (it == target.end()) throw std::logic_error("encoder has no tensor " + key);
    return it->second;
  };
  // The squeeze-and-excite weights are saved without the tower's prefix
  // ("MobilenetV3/expanded_conv_3/squeeze_excite/Conv/weights").
  auto resolve = [&](const std::string& name) {
    if (model.Find(prefix + name) == nullptr && model.Find("MobilenetV3/" + name) != nullptr) {
      return "MobilenetV3/" + name;
    }
    return prefix + name;
  };
  auto copy = [&](const std::string& layer, const std::string& weight, const std::string& bias,
                  const std::string& module, const std::string& kind, int stride) {
    const std::string w = resolve(layer + weight);
    if (stride > 0 && weight_stride.count(w) > 0 && weight_stride[w] != stride) {
      throw FileError(model.topology_file, "layer '" + prefix + layer + "' has stride " +
                                               std::to_string(weight_stride[w]) +
                                               ", MobileNetV3-Large has " + std::to_string(stride));
    }
    CopyInto(model, w, at(module + ".weight"), kind);
    CopyInto(model, resolve(layer + bias), at(module + ".bias"), "");
  };
  copy("Conv/", "Conv2D_weights", "Conv2D_bn_offset", "stem.conv", "conv", 2);
  const std::vector<V3BlockSpec>& specs = MobileNetV3LargeBlocks();
  for (int b = 0; b < static_cast<int>(specs.size()); ++b) {
    const std::string layer =
        b == 0 ? "expanded_conv/" : "expanded_conv_" + std::to_string(b) + "/";
    const std::string mod = "blocks." + std::to_string(b) + ".";
    if (b > 0) {
      copy(layer + "expand/", "Conv2D_weights", "Conv2D_bn_offset", mod + "expand.conv", "conv", 1);
    }
    copy(layer + "depthwise/", "depthwise_weights", "depthwise_bn_offset", mod + "depthwise.conv",
         "depthwise", specs[b].stride);
    if (specs[b].se > 0) {
      copy(layer + "squeeze_excite/Conv/", "weights", "biases", mod + "se.reduce", "conv", 1);
      copy(layer + "squeeze_excite/Conv_1/", "weights", "biases", mod + "se.expand", "conv", 1);
    }
    copy(layer + "project/", "Conv2D_weights", "Conv2D_bn_offset", mod + "project.conv", "conv", 1);
  }
}

void LoadKerasMobileNetV2(const TfjsModel& model, MobileNetV2EncoderImpl& encoder) {
  if (model.format != "layers-model") {
    throw FileError(model.topology_file,
                    "a MobileNetV2 encoder is imported from a TF.js layers "
                    "model, not a " +
                        model.format);
  }
  std::map<std::string, const json*> layers;
  for (const json& layer : LayerList(model)) {
    const std::string cls = layer.value("class_name", "");
    const std::string name =
        layer.contains("config") ? layer["config"].value("name", "") : layer.value("name", "");
    if (KnownLayerClasses().count(cls) == 0) {
      throw FileError(model.topology_file,
                      "unknown layer '" + name + "' of class '" + cls + "' in the model");
    }
    layers[name] = &layer;
  }
  std::map<std::string, torch::Tensor> target;
  for (const auto& item : encoder.named_parameters()) target[item.key()] = item.value();
  for (const auto& item : encoder.named_buffers()) target[item.key()] = item.value();
  auto at = [&](const std::string& key) {
    auto it = target.find(key);
    if (it == target.end()) throw std::logic_error("encoder has no tensor " + key);
    return it->second;
  };
  for (const ConvMapping& c : MobileNetV2Mapping()) {
    auto layer = layers.find(c.conv);
    if (layer == layers.end()) {
      throw FileError(model.topology_file,
                      "no layer '" + c.conv + "': not a Keras MobileNetV2 (width 1.0)");
    }
    const json& cfg = (*layer->second)["config"];
    const json strides = cfg.value("strides", json::array({1, 1}));
    if (strides != json::array({c.stride, c.stride})) {
      throw FileError(model.topology_file, "layer '" + c.conv + "' has strides " + strides.dump() +
                                               ", MobileNetV2 has " + std::to_string(c.stride));
    }
    const std::string kernel = c.kind == "depthwise" ? "/depthwise_kernel" : "/kernel";
    CopyInto(model, c.conv + kernel, at(c.module + ".conv.weight"), c.kind);
    CopyInto(model, c.bn + "/gamma", at(c.module + ".bn.weight"), "");
    CopyInto(model, c.bn + "/beta", at(c.module + ".bn.bias"), "");
    CopyInto(model, c.bn + "/moving_mean", at(c.module + ".bn.running_mean"), "");
    CopyInto(model, c.bn + "/moving_variance", at(c.module + ".bn.running_var"), "");
  }
}

void ImportOptions::Check() const {
  if (source.empty()) throw InputError("give the TF.js model folder to import");
  if (out.empty()) throw InputError("--out is required");
  if (encoder != "mobilenetv2" && encoder != "mobilenetv3") {
    throw InputError(
        "--encoder must be mobilenetv2 or mobilenetv3 (the encoders with an importer)");
  }
}

ImportResult ImportWeights(const ImportOptions& o) {
  o.Check();
  const TfjsModel model = ReadTfjsModel(o.source);
  std::shared_ptr<torch::nn::Module> encoder;
  ImportResult result;
  json origin = Origin(model, o.source);
  if (o.encoder == "mobilenetv3") {
    auto v3 = std::make_shared<MobileNetV3EncoderImpl>();
    LoadSlimMobileNetV3(model, *v3);
    encoder = v3;
    origin["architecture"] =
        "TF-slim MobileNetV3-Large, width 0.75, batch norms folded into the convolutions";
    result.meta = {{"format", kFormat}, {"encoder", o.encoder}, {"input", "rgb255"}};
  } else {
    auto v2 = std::make_shared<MobileNetV2EncoderImpl>();
    LoadKerasMobileNetV2(model, *v2);
    encoder = v2;
    result.meta = {{"format", kFormat}, {"encoder", o.encoder}, {"input", "rgb01"}};
  }
  result.meta["origin"] = origin;
  // Flat names ("blocks.3.expand.conv.weight"), so a reader finds each tensor by its full name.
  torch::serialize::OutputArchive archive;
  for (const auto& item : encoder->named_parameters()) archive.write(item.key(), item.value());
  for (const auto& item : encoder->named_buffers()) {
    archive.write(item.key(), item.value(), /*is_buffer=*/true);
  }
  archive.write(kMetaKey, c10::IValue(result.meta.dump()));
  for (const auto& p : encoder->parameters()) result.parameters += p.numel();
  result.tensors = static_cast<int>(encoder->parameters().size() + encoder->buffers().size());
  std::error_code ec;
  if (!o.out.parent_path().empty()) fs::create_directories(o.out.parent_path(), ec);
  if (ec) throw FileError(o.out.parent_path(), "cannot create the folder: " + ec.message());
  WriteFileAtomically(o.out, [&](std::ostream& out) { archive.save_to(out); });
  return result;
}

json LoadPretrainedEncoder(const fs::path& path, DamageSegmenter& net) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw FileError(path,
                    "no such encoder file (scripts/setup.sh imports it; or run jointdq "
                    "import-weights)");
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error&) {
    throw FileError(path, "not a jointdq encoder file (cannot read it as a libtorch archive)");
  }
  c10::IValue meta_value;
  if (!archive.try_read(kMetaKey, meta_value) || !meta_value.isString()) {
    throw FileError(path, "not a jointdq encoder file (no jointdq_meta)");
  }
  BoundedJson parsed = ParseBoundedJson(meta_value.toStringRef());
  if (!parsed.ok()) throw FileError(path, "corrupt encoder description: " + parsed.error);
  const json meta = std::move(parsed.value);
  if (JsonStringOr(meta, "format", "") != kFormat) {
    throw FileError(path, "not a jointdq encoder file (format '" +
                              JsonStringOr(meta, "format", "") +
                              "'); a whole model starts training with --init-from");
  }
  if (meta.value("encoder", "") != net->config().encoder) {
    throw FileError(path, "holds a " + meta.value("encoder", std::string("?")) +
                              " encoder, the network being trained has " + net->config().encoder);
  }
  torch::nn::Module& encoder = net->Encoder();
  torch::NoGradGuard no_grad;
  auto load = [&](const std::string& name, torch::Tensor& t) {
    torch::Tensor v;
    if (!archive.try_read(name, v)) {
      throw FileError(path, "the encoder file has no tensor '" + name + "'");
    }
    if (v.sizes() != t.sizes()) {
      throw FileError(path, "tensor '" + name + "' has shape " + ShapeText(v.sizes().vec()) +
                                ", the encoder expects " + ShapeText(t.sizes().vec()));
    }
    t.copy_(v.to(t.device()));
  };
  for (auto& item : encoder.named_parameters()) load(item.key(), item.value());
  for (auto& item : encoder.named_buffers()) load(item.key(), item.value());
  return meta;
}

fs::path DefaultPretrainedPath(const std::string& encoder) {
  // MobileNetV2's weights are ImageNet's (under a classifier head); MobileNetV3's were trained on
  // COCO as a detector's backbone.
  const fs::path name = encoder + (encoder == "mobilenetv3" ? "-coco.pt" : "-imagenet.pt");
  if (const char* env = std::getenv("JOINTDQ_PRETRAINED_DIR"); env && *env) {
    return fs::path(env) / name;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const auto& candidate : {exe.parent_path() / "../share/jointdq/models/pretrained" / name,
                                  exe.parent_path() / "../../../models/pretrained" / name}) {
      if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate);
    }
  }
#ifdef JOINTDQ_SOURCE_MODELS_DIR
  return fs::path(JOINTDQ_SOURCE_MODELS_DIR) / "pretrained" / name;
#else
  return fs::path("models") / "pretrained" / name;
#endif
}

}  // namespace jointdq::segment

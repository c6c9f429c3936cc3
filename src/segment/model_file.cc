#include "segment/model_file.h"

#include <torch/serialize.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace jointdq::segment {
namespace {

constexpr const char* kMetaKey = "jointdq_meta";

// Every parameter and buffer of `net` by its module name (the tensors themselves, not copies).
std::map<std::string, torch::Tensor> NamedTensors(DamageSegmenter& net) {
  std::map<std::string, torch::Tensor> named;
  for (const auto& item : net->named_parameters()) named[item.key()] = item.value();
  for (const auto& item : net->named_buffers()) named[item.key()] = item.value();
  return named;
}

std::string ShapeString(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// Loads the archive's tensors into `net`, checking every name and shape.
void LoadChecked(torch::serialize::InputArchive& archive, DamageSegmenter& net,
                 const std::filesystem::path& path) {
  std::map<std::string, std::vector<int64_t>> expected;
  for (const auto& item : net->named_parameters())
    expected[item.key()] = item.value().sizes().vec();
  for (const auto& item : net->named_buffers()) expected[item.key()] = item.value().sizes().vec();
  try {
    net->load(archive);
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    throw FileError(path,
                    "weights do not fit the architecture: " + what.substr(0, what.find('\n')));
  }
  auto check = [&](const std::string& name, const torch::Tensor& t) {
    auto it = expected.find(name);
    if (it != expected.end() && it->second != t.sizes().vec()) {
      throw FileError(path, "weights do not fit the architecture: parameter '" + name +
                                "' has shape " + ShapeString(t) + ", the network expects another");
    }
  };
  for (const auto& item : net->named_parameters()) check(item.key(), item.value());
  for (const auto& item : net->named_buffers()) check(item.key(), item.value());
}

torch::serialize::InputArchive OpenArchive(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path, "no such model file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error&) {
    throw FileError(path, "not a jointdq model file (cannot read it as a libtorch archive)");
  }
  return archive;
}

ModelInfo ReadInfo(torch::serialize::InputArchive& archive, const std::filesystem::path& path) {
  c10::IValue meta;
  if (!archive.try_read(kMetaKey, meta) || !meta.isString()) {
    throw FileError(path, "not a jointdq model file (no jointdq_meta)");
  }
  return ModelInfoFromDescription(meta.toStringRef(), path);
}

}  // namespace

void SaveModel(const std::filesystem::path& path, DamageSegmenter& net, const ModelInfo& info) {
  torch::serialize::OutputArchive archive;
  // Save from CPU so the file loads anywhere.
  const auto device = net->parameters().empty() ? torch::kCPU : net->parameters()[0].device();
  net->to(torch::kCPU);
  net->save(archive);
  net->to(device);
  archive.write(kMetaKey, c10::IValue(ToJson(info).dump()));
  WriteFileAtomically(path, [&](std::ostream& out) { archive.save_to(out); });
}

ModelInfo ReadModelInfo(const std::filesystem::path& path) {
  torch::serialize::InputArchive archive = OpenArchive(path);
  return ReadInfo(archive, path);
}

LoadedModel LoadModel(const std::filesystem::path& path) {
  torch::serialize::InputArchive archive = OpenArchive(path);
  LoadedModel model;
  model.info = ReadInfo(archive, path);
  model.net = DamageSegmenter(model.info.network);
  LoadChecked(archive, model.net, path);
  return model;
}

namespace {

// A resnet18 model starts a resnet34 one (the same stage widths, basic blocks): every weight of the
// smaller model is copied under its own name, and the blocks that only the deeper encoder has
// (layer1.2, layer2.2-3, layer3.2-5, layer4.2) start as identities: the batch norm that ends each
// one's residual branch has weight and bias 0, so the branch adds nothing and the block passes its
// (non-negative, post-ReLU) input through. The deeper network then computes exactly what the
// smaller one did, and training adds depth where it helps.
void DeepenInto(torch::serialize::InputArchive& archive, const std::filesystem::path& path,
                const NetworkConfig& source_config, DamageSegmenter& net) {
  DamageSegmenter source(source_config);
  LoadChecked(archive, source, path);
  torch::NoGradGuard no_grad;
  std::map<std::string, torch::Tensor> target = NamedTensors(net);
  std::set<std::string> copied;
  auto copy = [&](const std::string& name, const torch::Tensor& value) {
    auto it = target.find(name);
    if (it == target.end() || it->second.sizes() != value.sizes()) {
      throw FileError(path, "cannot start a resnet34 network from it: parameter '" + name +
                                "' has no counterpart of shape " + ShapeString(value));
    }
    it->second.copy_(value);
    copied.insert(name);
  };
  for (const auto& item : source->named_parameters()) copy(item.key(), item.value());
  for (const auto& item : source->named_buffers()) copy(item.key(), item.value());
  // The new blocks: zero the last batch norm of each residual branch.
  for (auto& [name, tensor] : target) {
    if (copied.count(name)) continue;
    const bool last_bn = name.find(".body.1.bn.weight") != std::string::npos ||
                         name.find(".body.1.bn.bias") != std::string::npos;
    if (last_bn) tensor.zero_();
  }
}

}  // namespace

void LoadWeightsInto(const std::filesystem::path& path, DamageSegmenter& net) {
  torch::serialize::InputArchive archive = OpenArchive(path);
  const ModelInfo info = ReadInfo(archive, path);
  const NetworkConfig& a = info.network;
  const NetworkConfig& b = net->config();
  auto describe = [](const NetworkConfig& c) {
    return c.encoder + ", width " + std::to_string(c.base_width) + ", FPN " +
           std::to_string(c.fpn_channels) + ", head stride " + std::to_string(c.head_stride);
  };
  const bool same_rest = a.base_width == b.base_width && a.fpn_channels == b.fpn_channels &&
                         a.head_stride == b.head_stride;
  if (same_rest && a.encoder == "resnet18" && b.encoder == "resnet34") {
    DeepenInto(archive, path, a, net);
    return;
  }
  if (a.encoder != b.encoder || !same_rest) {
    throw FileError(path, "its architecture (" + describe(a) +
                              ") differs from the one being trained (" + describe(b) +
                              "); only a resnet18 model can start a resnet34 one of the same "
                              "widths");
  }
  LoadChecked(archive, net, path);
}

LoadedModel AverageModels(const std::filesystem::path& a, const std::filesystem::path& b,
                          double weight_b) {
  if (!(weight_b >= 0 && weight_b <= 1)) {
    throw InputError("the weight of the second model must lie in [0, 1], not " +
                     std::to_string(weight_b));
  }
  LoadedModel first = LoadModel(a);
  LoadedModel out = LoadModel(b);
  const NetworkConfig &na = first.info.network, &nb = out.info.network;
  if (na.encoder != nb.encoder || na.base_width != nb.base_width ||
      na.fpn_channels != nb.fpn_channels || na.head_stride != nb.head_stride) {
    throw FileError(a, "its architecture differs from " + b.string() +
                           "'s: only models of one architecture can be averaged");
  }
  torch::NoGradGuard no_grad;
  const std::map<std::string, torch::Tensor> from_a = NamedTensors(first.net);
  for (auto& [name, t] : NamedTensors(out.net)) {
    if (!t.is_floating_point()) continue;  // e.g. batch norm's num_batches_tracked: b's
    t.mul_(weight_b).add_(from_a.at(name), 1 - weight_b);  // one architecture: the same names
  }
  nlohmann::json training = out.info.training;
  out.info.training = {{"averaged",
                        {{"first", a.filename().string()},
                         {"first_training", first.info.training},
                         {"second", b.filename().string()},
                         {"second_training", training},
                         {"weight_second", weight_b}}}};
  return out;
}

std::filesystem::path DefaultModelPath() {
  if (const char* env = std::getenv("JOINTDQ_MODEL"); env && *env) return env;
  const std::filesystem::path name = "jointdq-damage.pt";
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const auto& candidate : {exe.parent_path() / "../share/jointdq/models" / name,
                                  exe.parent_path() / "../../../models" / name}) {
      if (std::filesystem::is_regular_file(candidate, ec))
        return std::filesystem::weakly_canonical(candidate);
    }
  }
#ifdef JOINTDQ_SOURCE_MODELS_DIR
  const std::filesystem::path in_source = std::filesystem::path(JOINTDQ_SOURCE_MODELS_DIR) / name;
  if (std::filesystem::is_regular_file(in_source, ec)) return in_source;
#endif
  return std::filesystem::path("models") / name;
}

}  // namespace jointdq::segment

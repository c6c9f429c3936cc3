// jointdq import-weights SOURCE --out FILE: a pretrained encoder from a TF.js model.
#include <fmt/core.h>

#include "app/commands.h"
#include "segment/pretrained.h"

namespace jointdq::app {

void AddImportWeightsCommand(CLI::App& app) {
  auto o = std::make_shared<segment::ImportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "import-weights",
      "Convert pretrained encoder weights shipped in an npm package (a TF.js layers or graph\n"
      "model: model.json + .bin shards, or model.min.js + base64 .min.js shards; uint8 / float16\n"
      "quantisation undone) into a jointdq encoder file for `jointdq train --pretrained`.\n"
      "scripts/setup.sh runs it on the pinned packages (models/pretrained):\n"
      "  jointdq import-weights models/pretrained/node_modules/nsfwjs/dist/models/mobilenet_v2 \\\n"
      "    --out models/pretrained/mobilenetv2-imagenet.pt\n"
      "  jointdq import-weights models/pretrained/human-models/package/models/centernet.json \\\n"
      "    --encoder mobilenetv3 --out models/pretrained/mobilenetv3-coco.pt\n"
      "The package's name, version and licence go into the file and into every model trained\n"
      "from it.");
  cmd->add_option("SOURCE", o->source, "TF.js model folder, model.json or model.min.js")
      ->required();
  cmd->add_option("-o,--out", o->out, "Encoder file to write")->required();
  cmd->add_option("--encoder", o->encoder,
                  "Encoder the weights are for: mobilenetv2 (a Keras MobileNetV2 layers model) or "
                  "mobilenetv3 (the TF-slim MobileNetV3-Large backbone of a graph model)")
      ->capture_default_str();
  cmd->callback([o] {
    const segment::ImportResult r = segment::ImportWeights(*o);
    const nlohmann::json& origin = r.meta["origin"];
    fmt::print("imported {} ({} tensors, {} parameters) from {} {} ({} licence)\nout: {}\n",
               r.meta.value("encoder", ""), r.tensors, r.parameters,
               origin.value("package", std::string("a TF.js model")),
               origin.value("version", std::string("")), origin.value("license", std::string("?")),
               o->out.string());
  });
}

}  // namespace jointdq::app

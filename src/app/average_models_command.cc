// jointdq average-models A B --weight W --out FILE: a weight-space blend of two models.
#include <fmt/core.h>

#include "app/commands.h"
#include "segment/model_file.h"

namespace jointdq::app {

namespace {

struct AverageOptions {
  std::filesystem::path first, second, out;
  double weight = 0.5;
};

}  // namespace

void AddAverageModelsCommand(CLI::App& app) {
  auto o = std::make_shared<AverageOptions>();
  CLI::App* cmd = app.add_subcommand(
      "average-models",
      "Blend two models of one architecture in weight space: every weight of OUT is\n"
      "(1 - W) x FIRST + W x SECOND. With FIRST a model and SECOND its fine-tuning (on your\n"
      "own photos, say), the blend keeps more of what FIRST knew. OUT takes SECOND's working\n"
      "sizes and threshold; calibrate the threshold again on images it was not trained on.\n"
      "  jointdq average-models step1/model.pt step2/model.pt --weight 0.7 --out blend.pt");
  cmd->add_option("FIRST", o->first, "Model file (weight 1 - W)")->required();
  cmd->add_option("SECOND", o->second, "Model file of the same architecture (weight W)")
      ->required();
  cmd->add_option("-w,--weight", o->weight, "Weight of SECOND, 0 to 1")->capture_default_str();
  cmd->add_option("-o,--out", o->out, "Model file to write")->required();
  cmd->callback([o] {
    segment::LoadedModel m = segment::AverageModels(o->first, o->second, o->weight);
    segment::SaveModel(o->out, m.net, m.info);
    fmt::print("{} = {:.3g} x {} + {:.3g} x {}\n", o->out.string(), 1 - o->weight,
               o->first.string(), o->weight, o->second.string());
  });
}

}  // namespace jointdq::app

// jointdq evaluate-2d --pred DIR --gt DIR|JSON: 2D recall, error, IoU and F1.
#include <fmt/core.h>

#include "app/commands.h"
#include "core/atomic_file.h"
#include "segment/evaluate.h"

namespace jointdq::app {

void AddEvaluate2dCommand(CLI::App& app) {
  struct Args {
    std::filesystem::path pred, gt, json;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate-2d",
      "Score predicted damage masks against ground truth: mean recall (TP/GT) and mean error\n"
      "(FP/GT) per image, as in the paper's Table 1, plus IoU and F1.");
  cmd->add_option("--pred", a->pred,
                  "Predicted masks: a folder of PNGs or a `jointdq segment` output")
      ->required();
  cmd->add_option("--gt", a->gt,
                  "Ground truth: a folder of mask PNGs, a `jointdq synth` output, or VIA/COCO JSON")
      ->required();
  cmd->add_option("--json", a->json, "Also write the scores as JSON");
  cmd->callback([a] {
    const segment::Evaluation2d e = segment::Evaluate2d(a->pred, a->gt);
    if (!a->json.empty()) WriteTextFileAtomically(a->json, segment::ToJson(e).dump(2) + "\n");
    fmt::print("{}", segment::FormatTable(e));
  });
}

}  // namespace jointdq::app

// jointdq segment IMAGES... --out DIR: damage masks and colour-masked frames.
#include <fmt/core.h>

#include "app/commands.h"
#include "segment/segment_images.h"

namespace jointdq::app {

void AddSegmentCommand(CLI::App& app) {
  struct Args {
    std::vector<std::filesystem::path> images;
    segment::SegmentOptions options;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "segment",
      "Mark damage pixels in images with the segmentation model. Writes DIR/masks/<name>.png\n"
      "(0/255), DIR/colored/<name>.png (damage painted RGB 255,0,0: the colour-masked frames)\n"
      "and DIR/probability/<name>.png (damage probability).");
  cmd->add_option("IMAGES", a->images, "Image files or folders of images")->required();
  cmd->add_option("-o,--out", a->options.out_dir, "Output folder")->required();
  cmd->add_option("-m,--model", a->options.model, "Model file (default: the shipped model)");
  cmd->add_option("--threshold", a->options.threshold,
                  "Probability threshold (default: the model's)");
  cmd->add_option("--working-size", a->options.predict.working_size,
                  "Longer side the model sees, px (0: the model's own; larger finds smaller "
                  "spalls, slower)")
      ->capture_default_str();
  cmd->add_flag("--flip-average", a->options.predict.flip_average,
                "Also segment each image mirrored and average the two (twice the time)");
  cmd->add_option("--also-working-size", a->options.predict.also_sizes,
                  "Also segment each image at this working size, px, and average the "
                  "probabilities (repeatable; each adds a pass). Default: the sizes the model "
                  "was calibrated with, when --working-size is the model's own; 0: one pass")
      ->allow_extra_args(false);  // one size per --also-working-size
  cmd->add_option("--batch", a->options.batch_size, "Images per batch")->capture_default_str();
  cmd->add_option("--threads", a->options.threads, "CPU threads (0: all cores)")
      ->capture_default_str();
  cmd->add_option("--device", a->options.device, "auto | cpu | cuda")->capture_default_str();
  cmd->add_flag("--probability-16bit", a->options.probability_16bit, "16-bit probability PNGs");
  cmd->callback([a] {
    a->options.Check();
    const auto images = segment::ExpandImageArguments(a->images);
    const segment::SegmentSummary s = segment::SegmentImages(images, a->options);
    fmt::print(
        "segmented {} images ({:.2f} s per image); {:.2f} % of pixels marked damage\nout: {}\n",
        s.images, s.seconds_per_image, 100 * s.mean_damage_fraction, a->options.out_dir.string());
  });
}

}  // namespace jointdq::app

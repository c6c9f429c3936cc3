// jointdq train DATA... --out DIR: train the damage segmenter.
#include <fmt/core.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app/commands.h"
#include "segment/model_file.h"
#include "segment/pretrained.h"
#include "segment/train.h"

namespace jointdq::app {
namespace {

// Fine-tuning (--init-from) and resuming keep the architecture and working size of the model they
// start from, for each of those options not given on the command line: a network of another
// shape could not take the weights, and a smaller working size would lose the small spalls the
// model learned to see (the shipped model works at 1024 px, the option's default is 768).
void InheritArchitecture(const CLI::App& cmd, segment::TrainOptions& o) {
  const std::filesystem::path source =
      o.resume ? o.out_dir / "checkpoint" / "model.pt" : o.init_from;
  std::error_code ec;
  if (source.empty() || !std::filesystem::is_regular_file(source, ec)) return;
  const segment::ModelInfo m = segment::ReadModelInfo(source);
  std::vector<std::string> taken;
  auto take = [&](const char* flag, auto& field, const auto& value, const std::string& shown) {
    if (cmd.count(flag) > 0) return;
    field = value;
    taken.push_back(std::string(flag) + " " + shown);
  };
  take("--encoder", o.network.encoder, m.network.encoder, m.network.encoder);
  take("--width", o.network.base_width, m.network.base_width, std::to_string(m.network.base_width));
  take("--fpn-channels", o.network.fpn_channels, m.network.fpn_channels,
       std::to_string(m.network.fpn_channels));
  take("--head-stride", o.network.head_stride, m.network.head_stride,
       std::to_string(m.network.head_stride));
  take("--working-size", o.working_size, m.working_size, std::to_string(m.working_size));
  if (taken.empty()) return;
  std::string list;
  for (const std::string& t : taken) list += (list.empty() ? "" : ", ") + t;
  fmt::print("from {}: {}\n", source.string(), list);
  std::fflush(stdout);  // before the progress display on stderr
}

}  // namespace

void AddTrainCommand(CLI::App& app) {
  auto o = std::make_shared<segment::TrainOptions>();
  CLI::App* cmd = app.add_subcommand(
      "train",
      "Train the damage segmentation model (ResNet, MobileNetV2 or MobileNetV3 encoder + FPN\n"
      "decoder) on annotated images.\n"
      "DATA: VIA 2 JSON, COCO JSON, a folder with images/ + masks/, or a `jointdq synth` output;\n"
      "several may be mixed. Writes DIR/model.pt (best validation F1), DIR/checkpoint/ (every\n"
      "epoch, for --resume), DIR/history.csv and DIR/curves.png.");
  cmd->add_option("DATA", o->data, "Annotated datasets")->required();
  cmd->add_option("-o,--out", o->out_dir, "Output folder")->required();
  cmd->add_option("--encoder", o->network.encoder,
                  "resnet18 | resnet34 | resnet50 | resnet101 | mobilenetv2 (with --pretrained: "
                  "ImageNet weights from an npm package) | mobilenetv3 (with --pretrained: the "
                  "backbone of a COCO-trained detector from an npm package)")
      ->capture_default_str();
  auto pretrained = std::make_shared<std::string>();
  cmd->add_option("--pretrained", *pretrained,
                  "Start the encoder from pretrained weights: an encoder file from `jointdq "
                  "import-weights`, or no value for the one setup imports "
                  "(models/pretrained/mobilenetv2-imagenet.pt or mobilenetv3-coco.pt)")
      ->expected(0, 1)
      ->default_str("");
  cmd->add_option("--source-weights", o->source_weights,
                  "How often each DATA source is drawn, one weight per source in order, e.g. "
                  "1,1,0.5 (default: every image equally often)")
      ->delimiter(',');
  auto scale = std::make_shared<std::vector<double>>();
  cmd->add_option("--scale", *scale,
                  "Random rescale range of the training crops MIN,MAX (default 0.7,1.4; a low "
                  "MIN lets a crop hold a whole spall that fills much of a photo)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--appearance", o->augment.appearance_probability,
                  "Share of crops whose look is randomised: camera response, saturation, colour "
                  "cast, uneven light (0: off)")
      ->capture_default_str();
  cmd->add_option("--width", o->network.base_width,
                  "Channels of the first ResNet stage (64: torchvision)")
      ->capture_default_str();
  cmd->add_option("--fpn-channels", o->network.fpn_channels, "Channels of the pyramid levels")
      ->capture_default_str();
  cmd->add_option("--head-stride", o->network.head_stride,
                  "2: refine the logits to half the working resolution with the stem's "
                  "features; 4: Panoptic FPN head only")
      ->check(CLI::IsMember({2, 4}))
      ->capture_default_str();
  cmd->add_option("--working-size", o->working_size, "Longer image side the model sees, px")
      ->capture_default_str();
  cmd->add_option("--crop", o->augment.crop_size, "Training crop size, px (multiple of 32)")
      ->capture_default_str();
  cmd->add_option("--epochs", o->epochs, "Epochs")->capture_default_str();
  cmd->add_option("--batch", o->batch_size, "Crops per step")->capture_default_str();
  cmd->add_option("--steps", o->steps_per_epoch, "Steps per epoch (0: images / batch)")
      ->capture_default_str();
  cmd->add_option("--optimizer", o->optimizer, "adamw | sgd (momentum 0.9, as in the paper)")
      ->check(CLI::IsMember({"adamw", "sgd"}))
      ->capture_default_str();
  cmd->add_option("--lr", o->learning_rate, "Learning rate (default 2e-3 AdamW, 1e-2 SGD)");
  cmd->add_option("--weight-decay", o->weight_decay, "Weight decay")->capture_default_str();
  cmd->add_option("--encoder-lr-scale", o->encoder_lr_scale,
                  "The encoder's learning rate as a fraction of --lr (0 < s <= 1), e.g. 0.1 for "
                  "mobilenetv3, whose pretrained convolutions have their batch norms folded in")
      ->capture_default_str();
  cmd->add_option("--schedule", o->schedule,
                  "cosine | constant | paper (heads, then the encoder's stride-16 and -32 stages, "
                  "then all at lr/10)")
      ->check(CLI::IsMember({"cosine", "constant", "paper"}))
      ->capture_default_str();
  cmd->add_option("--val-fraction", o->val_fraction, "Share of images held out for validation")
      ->capture_default_str();
  cmd->add_option("--positive-weight", o->positive_weight, "Loss weight of damage pixels")
      ->capture_default_str();
  cmd->add_option("--dice", o->dice_over,
                  "batch: one soft Dice over each step's crops; crop: the mean Dice of the "
                  "damaged crops, so small spalls weigh as much as large ones")
      ->check(CLI::IsMember({"batch", "crop"}))
      ->capture_default_str();
  cmd->add_option("--focal-gamma", o->focal_gamma,
                  "Focal BCE: each pixel's term times (1 - p_true)^gamma, so hard pixels (spall "
                  "rims, faint spalls, stains) weigh more than easy ones; 0: plain BCE")
      ->capture_default_str();
  cmd->add_option("--damage-crops", o->augment.damage_centre,
                  "pixel: centre damage crops on a damage pixel drawn uniformly; region: on a "
                  "connected damage region drawn uniformly (small spalls as often as large)")
      ->check(CLI::IsMember({"pixel", "region"}))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed for the split, the augmentation and the weights")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "CPU threads (0: all cores)")->capture_default_str();
  cmd->add_option("--device", o->device, "auto | cpu | cuda")->capture_default_str();
  cmd->add_flag("--resume", o->resume,
                "Continue from DIR/checkpoint (with its architecture and working size unless "
                "given)");
  cmd->add_option("--init-from", o->init_from,
                  "Start from an earlier jointdq model (fine-tuning) with its architecture and "
                  "working size unless given, or a resnet18 model for a resnet34 network of the "
                  "same widths (--encoder resnet34; its extra blocks start as identities)");
  cmd->add_option("--max-hours", o->max_hours, "Stop after this much wall time (0: no limit)")
      ->capture_default_str();
  cmd->callback([o, cmd, pretrained, scale] {
    if (cmd->count("--pretrained") > 0) {
      o->pretrained = pretrained->empty() ? segment::DefaultPretrainedPath(o->network.encoder)
                                          : std::filesystem::path(*pretrained);
    }
    if (scale->size() == 2) {
      o->augment.min_scale = (*scale)[0];
      o->augment.max_scale = (*scale)[1];
    }
    InheritArchitecture(*cmd, *o);
    const segment::TrainResult r = segment::Train(*o);
    const segment::EpochRecord& last = r.history.back();
    fmt::print(
        "trained {} epochs{}; last epoch: loss {:.4f}, validation recall {:.1f} %, error {:.1f} %, "
        "IoU {:.3f}\nmodel: {}\n",
        last.epoch, r.stopped_early ? " (stopped at --max-hours; continue with --resume)" : "",
        last.train_loss, 100 * last.val_recall, 100 * last.val_error, last.val_iou,
        r.best_model.string());
  });
}

}  // namespace jointdq::app

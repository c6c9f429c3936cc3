// Training the damage segmenter (`jointdq train`): augmentation, class-imbalance-aware loss,
// SGD (the paper) or AdamW, optional staged schedule, a checkpoint every epoch with --resume,
// and per-epoch training/validation loss, recall and error in a CSV and a plot.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "segment/augment.h"
#include "segment/network_config.h"

namespace jointdq::segment {

struct TrainOptions {
  std::vector<std::filesystem::path> data;  // VIA/COCO JSON, mask folders, synth outputs
  std::filesystem::path out_dir;            // model.pt, checkpoint/, history.csv, curves.png
  NetworkConfig network;
  int working_size = 768;  // longer image side the model sees (px)
  AugmentOptions augment;
  int epochs = 30;
  int batch_size = 8;
  int steps_per_epoch = 0;          // 0: one pass over the training crops (images / batch)
  std::string optimizer = "adamw";  // adamw | sgd (momentum 0.9, weight decay 1e-4: the paper)
  double learning_rate = 0.0;       // 0: 2e-3 for AdamW, 1e-2 for SGD
  double weight_decay = 1e-4;
  // The encoder's learning rate as a fraction of the rest's (0 < s <= 1). An encoder without
  // batch norms (MobileNetV3, whose norms the source folded into its convolutions) has no scale
  // invariance: unfrozen at the heads' rate, it forgets what it was pretrained on.
  double encoder_lr_scale = 1.0;
  double momentum = 0.9;
  std::string schedule = "cosine";  // cosine | constant | paper (heads, stage 4+, all at lr/10)
  double val_fraction = 0.1;        // the paper: 90/10
  std::uint64_t seed = 1;
  int threads = 0;  // 0: every core
  std::string device = "auto";
  bool resume = false;              // continue from out_dir/checkpoint
  std::filesystem::path init_from;  // start from an earlier jointdq model (fine-tuning)
  // Start the encoder from a pretrained encoder file (segment/pretrained.h, `jointdq
  // import-weights`); the decoder and head start fresh. Not with init_from or resume.
  std::filesystem::path pretrained;
  // How often each data source is drawn, one weight per source in `data` (empty: every training
  // image equally often). A source of 20 real photos beside 900 renders needs a weight to be seen.
  std::vector<double> source_weights;
  double positive_weight = 3.0;  // BCE weight of damage pixels (damage is a few % of pixels)
  double dice_weight = 1.0;      // weight of the soft Dice term
  // "crop": the mean of each damaged crop's own Dice, so a small spall counts as much as a large
  // one (the default since model v6, whose recall it raised); "batch": one soft Dice over all
  // the crops of a step, where large spalls dominate (models v2-v5).
  std::string dice_over = "crop";
  // Focal modulation of the BCE: each pixel's term times (1 - p_t)^gamma, where p_t is the
  // probability given to its true class, so the pixels the model already gets right (most of
  // the sound surface, the spalls' cores) weigh little and the hard ones (rims, faint spalls,
  // stains) much. 0: plain weighted BCE.
  double focal_gamma = 0.0;
  double max_hours = 0.0;  // stop after this much wall time (after a checkpoint); 0: none

  void Check() const;
};

struct EpochRecord {
  int epoch = 0;
  double train_loss = 0, val_loss = 0;
  double val_recall = 0, val_error = 0, val_iou = 0, val_f1 = 0;  // mean per validation image
  double learning_rate = 0;
  double seconds = 0;
};

struct TrainResult {
  std::vector<EpochRecord> history;
  std::filesystem::path best_model;  // out_dir/model.pt (best validation F1)
  bool stopped_early = false;        // max_hours reached
};

// Throws InputError for bad options or data, and TrainingDiverged when the loss becomes NaN or
// explodes (the last good checkpoint stays on disk).
[[nodiscard]] TrainResult Train(const TrainOptions& options);

// The loss became NaN or exploded. An InputError: the user acts on it (a lower --lr, --resume).
class TrainingDiverged : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace jointdq::segment

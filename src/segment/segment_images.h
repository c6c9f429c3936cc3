// `jointdq segment`: damage masks, colour-masked frames and probability maps for a set of images.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/pixel_turn.h"
#include "segment/model_file.h"
#include "segment/predict_options.h"

namespace jointdq::segment {

struct SegmentOptions {
  std::filesystem::path model;  // empty: DefaultModelPath()
  std::filesystem::path out_dir;
  std::string device = "auto";
  int threads = 0;         // 0: every core
  int batch_size = 1;      // images of one size are batched (1 is fastest on a CPU)
  double threshold = -1;   // probability threshold; < 0: the model's own (0.5)
  PredictOptions predict;  // working size and mirrored averaging
  bool probability_16bit = false;
  // Each image is turned by this for the model, and what the model finds is turned back, so
  // the outputs keep the image's orientation. jointdq run segments frames turned back to how
  // the camera stored them, so that photos held either way up are seen alike.
  PixelTurn model_turn;
  bool quiet = false;  // no progress display
  void Check() const;
};

struct SegmentSummary {
  size_t images = 0;
  double seconds_per_image = 0;
  double mean_damage_fraction = 0;  // share of pixels marked damage
};

// For each image writes out_dir/masks/<stem>.png (0/255), out_dir/colored/<stem>.png (damage
// pixels set to RGB 255,0,0, others unchanged) and out_dir/probability/<stem>.png (8- or 16-bit).
// Inputs are checked first; every file is written atomically.
SegmentSummary SegmentImages(const std::vector<std::filesystem::path>& images,
                             const SegmentOptions& options);
// The same with a model already loaded (options.model is then not read).
SegmentSummary SegmentImages(const std::vector<std::filesystem::path>& images,
                             const SegmentOptions& options, LoadedModel model);

// Expands folders into their image files (sorted); files are kept as given.
[[nodiscard]] std::vector<std::filesystem::path> ExpandImageArguments(
    const std::vector<std::filesystem::path>& args);

}  // namespace jointdq::segment

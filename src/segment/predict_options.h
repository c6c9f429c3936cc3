// How whole images are fed to the segmenter at inference (no libtorch needed to include).
#pragma once

#include <vector>

namespace jointdq::segment {

struct PredictOptions {
  int working_size = 0;       // longer side the network sees (px); 0: the model's own
  bool flip_average = false;  // also run the mirrored image and average the two probabilities
  // Also run at these working sizes (px) and average the probabilities at full resolution.
  // Empty: the model's own further sizes (ModelInfo::also_working_sizes) when working_size is
  // the model's own too, else none. {0}: none, one pass at the working size.
  std::vector<int> also_sizes;
  // Throws InputError naming --working-size when it is out of range.
  void Check() const;
};

}  // namespace jointdq::segment

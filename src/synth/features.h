// Evaluation of a scene's spalls, groove, lines and blobs at a point of the slab plane.
// Geometry (heightfield.cc), colour (textures.cc) and lighting (lighting.cc) all ask these
// functions, so every stage sees the same shapes.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/scene.h"

namespace jointdq::synth {

// Half width of the groove at x (the sawn edge wavers by a fraction of a mm).
[[nodiscard]] double GrooveHalfWidth(const SceneSpec& spec, double x_mm);

struct SpallSample {
  bool inside = false;
  double depth_mm = 0;    // below the slab surface, > 0 inside
  bool stone = false;     // on an exposed coarse aggregate particle
  int stone_palette = 0;  // aggregate_palette index
  std::uint64_t stone_id = 0;
  float fracture = 0;  // fracture-surface noise in [-1, 1], for colour
};

// The deepest spall at (x, y), if any. `half_width_mm` is GrooveHalfWidth(spec, x).
[[nodiscard]] SpallSample EvaluateSpalls(const SceneSpec& spec, double x_mm, double y_mm,
                                         double half_width_mm);

// Lines and blobs binned in square tiles, for fast lookup by position.
class FeatureIndex {
 public:
  explicit FeatureIndex(const SceneSpec& spec);

  struct LineHit {
    const Polyline* line = nullptr;
    double distance_mm = 0;  // to the polyline's centre line
  };
  // Every polyline whose centre line passes within its half width of (x, y), with the distance
  // (the nearest segment per polyline).
  void Lines(double x_mm, double y_mm, std::vector<LineHit>& out) const;
  // Every blob whose bounding circle holds (x, y), with its normalised radius r (0 at the centre,
  // 1 at the outline, after outline noise); only r < `max_r` are returned.
  struct BlobHit {
    const Blob* blob = nullptr;
    double r = 0;
  };
  void Blobs(double x_mm, double y_mm, double max_r, std::vector<BlobHit>& out) const;

 private:
  struct Segment {
    Eigen::Vector2d a, b;
    int line = 0;
  };
  [[nodiscard]] int Bin(double x_mm, double y_mm) const;
  const SceneSpec& spec_;
  double bin_mm_ = 16;
  double x0_ = 0, y0_ = 0;
  int nbx_ = 1, nby_ = 1;
  std::vector<Segment> segments_;
  std::vector<std::vector<int>> segment_bins_;
  std::vector<std::vector<int>> blob_bins_;
};

}  // namespace jointdq::synth

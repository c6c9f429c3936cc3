#include "synth/features.h"

#include <algorithm>
#include <cmath>

#include "synth/noise.h"
#include "synth/random.h"

namespace jointdq::synth {
namespace {

inline double Clamp01(double v) { return v < 0 ? 0 : v > 1 ? 1 : v; }

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? Clamp01((p - a).dot(ab) / len2) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

double GrooveHalfWidth(const SceneSpec& spec, double x_mm) {
  return spec.groove_width_mm / 2 + 0.12 * ValueNoise(spec.seed + 11, x_mm, 0.5, 4.0);
}

SpallSample EvaluateSpalls(const SceneSpec& spec, double x_mm, double y_mm, double half_width_mm) {
  SpallSample best;
  for (const SpallSpec& s : spec.spalls) {
    const double half_length = s.length_mm / 2;
    const double t = (x_mm - s.x_center_mm) / half_length;
    if (t <= -1.0 || t >= 1.0) continue;
    const double e = s.side * y_mm - half_width_mm;  // distance from the groove edge into the slab
    if (e < 0 || e > s.width_mm + 4) continue;
    // Width profile along x: widest at `skew`, ragged by 1D noise.
    const double tp = t < s.skew ? (t - s.skew) / (1 + s.skew) : (t - s.skew) / (1 - s.skew);
    const double profile = std::pow(std::max(0.0, 1 - std::pow(std::abs(tp), 2.2)), 0.6);
    const double ragged = 0.72 + 0.28 * Fbm(s.seed, x_mm, 0, std::max(4.0, s.length_mm * 0.2), 3);
    const double w = std::min(s.width_mm, s.width_mm * profile * ragged);
    // Small-scale irregularity of the broken outline.
    const double en = e + 0.35 * std::min(4.0, w) * Fbm(s.seed + 1, x_mm, y_mm, 2.5, 2);
    if (en >= w || w <= 0.3) continue;
    const double q = Clamp01(en / w);
    const double wall_mm = std::clamp(0.35 * w, 0.8, 3.0);
    const double rim = Clamp01((w - en) / wall_mm);
    const float fracture = Fbm(s.seed + 2, x_mm, y_mm, 5.0, 4);
    double depth =
        s.depth_mm * std::sqrt(rim) * (1 - 0.6 * std::pow(q, 1.3)) * (0.8 + 0.2 * fracture);
    depth += 0.4 * rim * Fbm(s.seed + 3, x_mm, y_mm, 1.2, 2);  // fine fracture roughness
    SpallSample sample;
    sample.inside = true;
    sample.fracture = fracture;
    // Exposed coarse aggregate: rounded particles standing out of the fracture surface.
    const double agg_mm = spec.look.coarse_aggregate_mm;
    const double warp = 0.25 * agg_mm;
    const CellSample c =
        Cellular(spec.seed + 5, x_mm + warp * ValueNoise(spec.seed + 6, x_mm, y_mm, agg_mm * 0.4),
                 y_mm + warp * ValueNoise(spec.seed + 7, x_mm, y_mm, agg_mm * 0.4), agg_mm);
    const double radius = 0.28 + 0.2 * HashUnit(c.id);
    if (HashUnit(c.id >> 7) < 0.75 && c.f1 < radius) {
      const double k = c.f1 / radius;
      const double bump = 0.45 * radius * agg_mm * std::sqrt(1 - k * k);
      const double stone_depth = depth - bump * rim;
      sample.stone = stone_depth < depth - 0.05;
      depth = stone_depth;
      sample.stone_palette = static_cast<int>((c.id >> 20) % 5);
      sample.stone_id = c.id;
    }
    sample.depth_mm = std::max(depth, 0.35 * rim + 0.05);
    if (!best.inside || sample.depth_mm > best.depth_mm) best = sample;
  }
  return best;
}

FeatureIndex::FeatureIndex(const SceneSpec& spec) : spec_(spec) {
  const Box2& d = spec.domain;
  x0_ = d.x0 - 200;
  y0_ = d.y0 - 200;
  nbx_ = std::max(1, static_cast<int>(std::ceil((d.width() + 400) / bin_mm_)));
  nby_ = std::max(1, static_cast<int>(std::ceil((d.height() + 400) / bin_mm_)));
  segment_bins_.resize(static_cast<size_t>(nbx_) * nby_);
  blob_bins_.resize(static_cast<size_t>(nbx_) * nby_);
  auto for_bins = [&](double xa, double ya, double xb, double yb, auto&& fn) {
    const int i0 = std::clamp(static_cast<int>(std::floor((xa - x0_) / bin_mm_)), 0, nbx_ - 1);
    const int i1 = std::clamp(static_cast<int>(std::floor((xb - x0_) / bin_mm_)), 0, nbx_ - 1);
    const int j0 = std::clamp(static_cast<int>(std::floor((ya - y0_) / bin_mm_)), 0, nby_ - 1);
    const int j1 = std::clamp(static_cast<int>(std::floor((yb - y0_) / bin_mm_)), 0, nby_ - 1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) fn(static_cast<size_t>(j) * nbx_ + i);
    }
  };
  for (size_t l = 0; l < spec.lines.size(); ++l) {
    const Polyline& line = spec.lines[l];
    const double r = line.width_mm;
    for (size_t k = 0; k + 1 < line.points.size(); ++k) {
      const Eigen::Vector2d a = line.points[k], b = line.points[k + 1];
      const int id = static_cast<int>(segments_.size());
      segments_.push_back({a, b, static_cast<int>(l)});
      for_bins(std::min(a.x(), b.x()) - r, std::min(a.y(), b.y()) - r, std::max(a.x(), b.x()) + r,
               std::max(a.y(), b.y()) + r, [&](size_t bin) { segment_bins_[bin].push_back(id); });
    }
  }
  for (size_t k = 0; k < spec.blobs.size(); ++k) {
    const Blob& b = spec.blobs[k];
    const double r = b.radius_mm * 1.4;
    for_bins(b.center_mm.x() - r, b.center_mm.y() - r, b.center_mm.x() + r, b.center_mm.y() + r,
             [&](size_t bin) { blob_bins_[bin].push_back(static_cast<int>(k)); });
  }
}

int FeatureIndex::Bin(double x_mm, double y_mm) const {
  const int i = static_cast<int>(std::floor((x_mm - x0_) / bin_mm_));
  const int j = static_cast<int>(std::floor((y_mm - y0_) / bin_mm_));
  if (i < 0 || j < 0 || i >= nbx_ || j >= nby_) return -1;
  return j * nbx_ + i;
}

void FeatureIndex::Lines(double x_mm, double y_mm, std::vector<LineHit>& out) const {
  out.clear();
  const int bin = Bin(x_mm, y_mm);
  if (bin < 0) return;
  const Eigen::Vector2d p(x_mm, y_mm);
  for (int id : segment_bins_[bin]) {
    const Segment& s = segments_[id];
    const Polyline& line = spec_.lines[s.line];
    const double d = DistanceToSegment(p, s.a, s.b);
    if (d >= line.width_mm / 2) continue;
    bool merged = false;
    for (LineHit& h : out) {
      if (h.line == &line) {
        h.distance_mm = std::min(h.distance_mm, d);
        merged = true;
      }
    }
    if (!merged) out.push_back({&line, d});
  }
}

void FeatureIndex::Blobs(double x_mm, double y_mm, double max_r, std::vector<BlobHit>& out) const {
  out.clear();
  const int bin = Bin(x_mm, y_mm);
  if (bin < 0) return;
  for (int id : blob_bins_[bin]) {
    const Blob& b = spec_.blobs[id];
    const double dx = x_mm - b.center_mm.x(), dy = y_mm - b.center_mm.y();
    const double c = std::cos(b.angle_rad), s = std::sin(b.angle_rad);
    const double u = (c * dx + s * dy) / b.radius_mm;
    const double v = (-s * dx + c * dy) / (b.radius_mm * b.aspect);
    double r = std::sqrt(u * u + v * v);
    if (r > 1.5) continue;
    // Irregular outlines: stains and shadows are very ragged, stones a little.
    const double ragged = b.kind == Blob::Kind::kStain || b.kind == Blob::Kind::kShadow ? 0.35
                          : b.kind == Blob::Kind::kPebble                               ? 0.12
                                                                                        : 0.25;
    r += ragged * Fbm(b.seed, x_mm, y_mm, b.radius_mm * 0.5, 3);
    if (r < max_r) out.push_back({&b, r});
  }
}

}  // namespace jointdq::synth

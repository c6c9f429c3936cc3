#include "reconstruct/view_fusion.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "core/error.h"
#include "core/parallel.h"
#include "reconstruct/dense_internal.h"

namespace jointdq::reconstruct {

double ViewResolutionWeight(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& point) {
  const Eigen::Vector3d d = camera_center - point;
  const double d2 = d.squaredNorm();
  if (!(d2 > 0) || d.z() <= 0) return 0;
  return d.z() / (d2 * std::sqrt(d2));
}

std::uint8_t WeightedMedian(std::vector<std::pair<std::uint8_t, double>>& samples) {
  if (samples.empty()) throw std::invalid_argument("WeightedMedian: no samples");
  std::sort(samples.begin(), samples.end());
  double total = 0;
  for (const auto& sample : samples) total += sample.second;
  double below = 0;
  for (const auto& [value, weight] : samples) {
    below += weight;
    if (below > 0.5 * total) return value;
  }
  return samples.back().first;
}

namespace detail {

float SampleGrey(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  auto at = [&](int yy, int xx) { return m.at<float>(yy, xx); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
         fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1));
}

cv::Mat ReadColorFrame(const std::filesystem::path& path, const CameraIntrinsics& intrinsics) {
  cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw FileError(path, "cannot read the image");
  if (bgr.cols != intrinsics.width || bgr.rows != intrinsics.height) {
    throw FileError(path, fmt::format("is {}x{}, the frames {}x{}", bgr.cols, bgr.rows,
                                      intrinsics.width, intrinsics.height));
  }
  return bgr;
}

cv::Mat ReadProbabilityMap(const std::filesystem::path& path, const cv::Size& size) {
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_ANYDEPTH);
  if (raw.empty() || raw.channels() != 1) {
    throw FileError(path, "cannot read it as a grey probability map");
  }
  if (raw.cols != size.width || raw.rows != size.height) {
    throw FileError(path, "has another size than its frame");
  }
  cv::Mat prob;
  raw.convertTo(prob, CV_32F, raw.depth() == CV_16U ? 1.0 / 65535.0 : 1.0 / 255.0);
  return prob;
}

namespace {

// The height field (DenseResult::height) that decides which views see a vertex.
struct HeightField {
  const cv::Mat& height;
  double x0, y0, cell;
  double top;  // the highest surface point: a ray above it is out in the open
};

HeightField FieldOf(const DenseResult& r) {
  double top = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : r.mesh.positions) top = std::max(top, p.z());
  return {r.height, r.x0, r.y0, r.cell, top};
}

// Whether the camera at `center` sees the surface point p: a march from p towards it, one cell
// of horizontal travel at a time, until the ray is above the whole surface or leaves the grid;
// a cell more than half a cell above the ray hides p.
bool Visible(const HeightField& f, const Eigen::Vector3d& p, const Eigen::Vector3d& center) {
  const double cell = f.cell;
  const Eigen::Vector3d d = center - p;
  const double horizontal = std::hypot(d.x(), d.y());
  if (d.z() <= 0) return false;
  if (horizontal < cell) return true;
  const double rise = d.z() / horizontal;  // height gained per unit of horizontal travel
  const double inv_cell = 1.0 / cell;
  // Grid coordinates of p and of a unit of horizontal travel.
  const double gx0 = (p.x() - f.x0) * inv_cell, gy0 = (p.y() - f.y0) * inv_cell;
  const double ux = d.x() / horizontal * inv_cell, uy = d.y() / horizontal * inv_cell;
  const double above = f.top + cell, half = 0.5 * cell;
  for (double s = cell; s < horizontal; s += cell) {
    const double ray_z = p.z() + rise * s;
    if (ray_z > above) return true;
    const int gx = RoundToInt(gx0 + ux * s), gy = RoundToInt(gy0 + uy * s);
    if (gx < 0 || gy < 0 || gx >= f.height.cols || gy >= f.height.rows) return true;
    const float h = f.height.at<float>(gy, gx);
    if (!std::isnan(h) && h > ray_z + half) return false;
  }
  return true;
}

// What each colour view sees of each fused vertex, at k * views + (the view's index) for the
// k-th of `vertices`.
struct ViewSamples {
  size_t views = 0;
  std::vector<std::uint32_t> vertices;  // the mesh vertices fused, in order
  std::vector<Rgb8> color;
  std::vector<std::uint16_t> probability;  // x 65535; empty without probability maps
  std::vector<std::uint8_t> seen;          // 1 where the view sees the vertex
};

// Samples the frames `color_ids` at every vertex of `vertices` that they see, a frame per work
// item.
ViewSamples SampleViews(const DenseInput& in, const std::vector<int>& color_ids, int threads,
                        const DenseResult& r, std::vector<std::uint32_t> vertices) {
  const std::vector<Eigen::Vector3d>& positions = r.mesh.positions;
  const size_t nv = vertices.size(), nc = color_ids.size();
  ViewSamples samples;
  samples.views = nc;
  samples.vertices = std::move(vertices);
  samples.color.resize(nv * nc);
  samples.probability.resize(in.probability.empty() ? 0 : nv * nc);
  samples.seen.assign(nv * nc, 0);
  const HeightField field = FieldOf(r);
  ParallelFor(static_cast<int>(nc), threads, [&](int ci) {
    const size_t f = static_cast<size_t>(color_ids[static_cast<size_t>(ci)]);
    const CameraIntrinsics& k = in.cameras.ForFrame(static_cast<int>(f));
    const cv::Mat bgr = ReadColorFrame(in.colors.empty() ? in.frames[f] : in.colors[f], k);
    const cv::Mat prob =
        in.probability.empty() ? cv::Mat() : ReadProbabilityMap(in.probability[f], bgr.size());
    const Pose& pose = *in.cam_from_world[f];
    const Eigen::Vector3d center = CameraCenter(pose);
    for (size_t kv = 0; kv < nv; ++kv) {
      const Eigen::Vector3d& p = positions[samples.vertices[kv]];
      const Eigen::Vector3d pc = pose * p;
      if (pc.z() <= 0) continue;
      const Eigen::Vector2d uv = k.Project(pc);
      if (!(uv.x() >= 0 && uv.y() >= 0 && uv.x() <= bgr.cols - 1 && uv.y() <= bgr.rows - 1)) {
        continue;
      }
      if (!Visible(field, p, center)) continue;
      // Nearest pixel: the colour-masked frames' red is categorical, a blend with the
      // neighbouring grey would be neither damage nor surface.
      const cv::Vec3b c = bgr.at<cv::Vec3b>(RoundToInt(uv.y()), RoundToInt(uv.x()));
      const size_t s = kv * nc + static_cast<size_t>(ci);
      samples.color[s] = Rgb8{c[2], c[1], c[0]};
      if (!prob.empty()) {
        samples.probability[s] = static_cast<std::uint16_t>(
            RoundToInt(std::clamp(SampleGrey(prob, uv.x(), uv.y()), 0.f, 1.f) * 65535.f));
      }
      samples.seen[s] = 1;
    }
  });
  return samples;
}

// Each sampled vertex's colour, the per-channel weighted median of the views that see it, and
// its damage, their weighted mean probability (when `mesh.damage` is sized); unseen vertices stay
// grey (and 0). `centers`: the views' camera centres. Vertices in blocks, a block per work item.
void VoteVertices(const ViewSamples& samples, const std::vector<Eigen::Vector3d>& centers,
                  bool weight_by_resolution, int threads, ColoredMesh& mesh) {
  const size_t nc = samples.views, nv = samples.vertices.size();
  constexpr size_t kBlock = 4096;
  const int blocks = static_cast<int>((nv + kBlock - 1) / kBlock);
  ParallelFor(blocks, threads, [&](int b) {
    ViewVote vote;
    const size_t end = std::min(nv, (static_cast<size_t>(b) + 1) * kBlock);
    for (size_t kv = static_cast<size_t>(b) * kBlock; kv < end; ++kv) {
      const size_t v = samples.vertices[kv];
      vote.Clear();
      for (size_t ci = 0; ci < nc; ++ci) {
        const size_t s = kv * nc + ci;
        if (!samples.seen[s]) continue;
        const double w =
            weight_by_resolution ? ViewResolutionWeight(centers[ci], mesh.positions[v]) : 1;
        if (!(w > 0)) continue;
        vote.Add(samples.color[s], w, samples.probability.empty() ? 0 : samples.probability[s]);
      }
      if (vote.Empty()) continue;
      mesh.colors[v] = vote.Color();
      if (!mesh.damage.empty()) mesh.damage[v] = vote.Probability();
    }
  });
}

}  // namespace

void FuseViews(const DenseInput& in, const std::vector<int>& color_ids, const DenseOptions& o,
               const std::vector<char>& keep, DenseResult& r) {
  ColoredMesh& mesh = r.mesh;
  const size_t nv = mesh.positions.size();
  if (!keep.empty() && keep.size() != nv) {
    throw std::invalid_argument("FuseViews: one keep flag per vertex");
  }
  r.color_views = static_cast<int>(color_ids.size());
  std::vector<std::uint32_t> vertices;
  vertices.reserve(nv);
  for (size_t v = 0; v < nv; ++v) {
    if (keep.empty() || keep[v]) vertices.push_back(static_cast<std::uint32_t>(v));
  }
  const ViewSamples samples = SampleViews(in, color_ids, o.threads, r, std::move(vertices));
  // Each view's vote is weighted by how finely it resolves the surface there when
  // `color_weight_by_resolution`: pixels per mm^2 of a horizontal surface, cos(incidence) / d^2.
  std::vector<Eigen::Vector3d> centers(color_ids.size());
  for (size_t ci = 0; ci < color_ids.size(); ++ci) {
    centers[ci] = CameraCenter(*in.cam_from_world[static_cast<size_t>(color_ids[ci])]);
  }
  mesh.colors.assign(nv, Rgb8{128, 128, 128});
  if (!in.probability.empty()) mesh.damage.assign(nv, 0.f);
  VoteVertices(samples, centers, o.color_weight_by_resolution, o.threads, mesh);
}

}  // namespace detail
}  // namespace jointdq::reconstruct

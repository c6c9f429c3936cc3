#include "metrics/surface_distance.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace jointdq {

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

MeshDistance::MeshDistance(const ColoredMesh& mesh, double max_distance)
    : mesh_(mesh), max_distance_(max_distance), bucket_(max_distance) {
  if (!(max_distance > 0)) throw InputError("MeshDistance: max distance must be positive");
  if (mesh.positions.empty() || mesh.triangles.empty()) {
    throw InputError("MeshDistance: the mesh has no triangles");
  }
  lower_ = upper_ = mesh.positions.front();
  for (const auto& p : mesh.positions) {
    lower_ = lower_.cwiseMin(p);
    upper_ = upper_.cwiseMax(p);
  }
  // At most ~8 M buckets: grow them for huge extents.
  const Eigen::Vector3d extent = upper_ - lower_;
  while ((extent.x() / bucket_ + 1) * (extent.y() / bucket_ + 1) * (extent.z() / bucket_ + 1) >
         8.0e6) {
    bucket_ *= 1.5;
  }
  nx_ = static_cast<int>(extent.x() / bucket_) + 1;
  ny_ = static_cast<int>(extent.y() / bucket_) + 1;
  nz_ = static_cast<int>(extent.z() / bucket_) + 1;
  auto cell = [&](double v, double lo, int n) {
    return std::clamp(static_cast<int>((v - lo) / bucket_), 0, n - 1);
  };
  std::vector<std::uint32_t> counts(static_cast<size_t>(nx_) * ny_ * nz_ + 1, 0);
  auto for_each_bucket = [&](const Triangle& t, auto&& fn) {
    const Eigen::Vector3d& a = mesh.positions[t[0]];
    const Eigen::Vector3d& b = mesh.positions[t[1]];
    const Eigen::Vector3d& c = mesh.positions[t[2]];
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    for (int z = cell(lo.z(), lower_.z(), nz_); z <= cell(hi.z(), lower_.z(), nz_); ++z)
      for (int y = cell(lo.y(), lower_.y(), ny_); y <= cell(hi.y(), lower_.y(), ny_); ++y)
        for (int x = cell(lo.x(), lower_.x(), nx_); x <= cell(hi.x(), lower_.x(), nx_); ++x)
          fn(Bucket(x, y, z));
  };
  for (const Triangle& t : mesh.triangles) for_each_bucket(t, [&](long b) { ++counts[b + 1]; });
  for (size_t i = 1; i < counts.size(); ++i) counts[i] += counts[i - 1];
  start_ = counts;
  triangles_.resize(counts.back());
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for_each_bucket(mesh.triangles[i],
                    [&](long b) { triangles_[fill[b]++] = static_cast<std::uint32_t>(i); });
  }
}

long MeshDistance::Bucket(int x, int y, int z) const {
  return (static_cast<long>(z) * ny_ + y) * nx_ + x;
}

double MeshDistance::Distance(const Eigen::Vector3d& p) const {
  double best2 = 0;
  (void)Closest(p, &best2);
  return std::sqrt(best2);
}

Eigen::Vector3d MeshDistance::ClosestPoint(const Eigen::Vector3d& p) const {
  double best2 = 0;
  return Closest(p, &best2);
}

Eigen::Vector3d MeshDistance::Closest(const Eigen::Vector3d& p, double* distance2) const {
  double best2 = max_distance_ * max_distance_;
  Eigen::Vector3d best = p;
  const int cx = static_cast<int>(std::floor((p.x() - lower_.x()) / bucket_));
  const int cy = static_cast<int>(std::floor((p.y() - lower_.y()) / bucket_));
  const int cz = static_cast<int>(std::floor((p.z() - lower_.z()) / bucket_));
  for (int z = std::max(0, cz - 1); z <= std::min(nz_ - 1, cz + 1); ++z) {
    for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
        const long b = Bucket(x, y, z);
        for (std::uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
          const Triangle& t = mesh_.triangles[triangles_[k]];
          const Eigen::Vector3d q = ClosestPointOnTriangle(
              p, mesh_.positions[t[0]], mesh_.positions[t[1]], mesh_.positions[t[2]]);
          const double d2 = (q - p).squaredNorm();
          if (d2 < best2) {
            best2 = d2;
            best = q;
          }
        }
      }
    }
  }
  *distance2 = best2;
  return best;
}

DistanceSummary Summarize(std::vector<double> d) {
  DistanceSummary s;
  s.count = static_cast<int>(d.size());
  if (d.empty()) return s;
  std::sort(d.begin(), d.end());
  auto at = [&](double q) {
    return d[std::min(d.size() - 1, static_cast<size_t>(q * (d.size() - 1) + 0.5))];
  };
  s.median = at(0.5);
  s.p90 = at(0.9);
  s.max = d.back();
  double sum = 0;
  for (double v : d) sum += v;
  s.mean = sum / d.size();
  return s;
}

}  // namespace jointdq

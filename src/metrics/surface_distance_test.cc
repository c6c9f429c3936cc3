#include "metrics/surface_distance.h"

#include <gtest/gtest.h>

#include <random>

namespace jointdq {
namespace {

// A 10 x 10 square in z = 0 made of two triangles.
ColoredMesh Square() {
  ColoredMesh m;
  m.positions = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
  m.colors.assign(4, Rgb8{});
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(SurfaceDistance, ClosestPointCoversFaceEdgeAndVertex) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(
      ClosestPointOnTriangle({0.2, 0.2, 3}, a, b, c).isApprox(Eigen::Vector3d(0.2, 0.2, 0)));
  EXPECT_TRUE(ClosestPointOnTriangle({0.5, -2, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(ClosestPointOnTriangle({-1, -1, 1}, a, b, c).isApprox(a));
  EXPECT_TRUE(ClosestPointOnTriangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

TEST(SurfaceDistance, MatchesTheAnalyticDistanceAndCaps) {
  const ColoredMesh m = Square();
  const MeshDistance d(m, 2.0);
  EXPECT_NEAR(d.Distance({5, 5, 0.7}), 0.7, 1e-12);
  EXPECT_NEAR(d.Distance({5, 5, -1.2}), 1.2, 1e-12);
  EXPECT_NEAR(d.Distance({11, 5, 0}), 1.0, 1e-12);              // beside an edge
  EXPECT_NEAR(d.Distance({11, 11, 1}), std::sqrt(3.0), 1e-12);  // beyond a corner
  EXPECT_DOUBLE_EQ(d.Distance({5, 5, 9}), 2.0);                 // capped
  EXPECT_DOUBLE_EQ(d.Distance({50, 50, 0}), 2.0);               // far outside the grid
}

TEST(SurfaceDistance, AgreesWithBruteForceOnAFineMesh) {
  ColoredMesh m;
  const int n = 40;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) m.positions.emplace_back(x * 0.5, y * 0.5, std::sin(x * 0.3) * 2);
  m.colors.assign(m.positions.size(), Rgb8{});
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const auto i = static_cast<std::uint32_t>(y * (n + 1) + x);
      m.triangles.push_back({i, i + 1, i + n + 2});
      m.triangles.push_back({i, i + n + 2, i + n + 1});
    }
  }
  const MeshDistance d(m, 1.5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 21), h(-3, 3);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), h(rng));
    double brute = 1.5;
    for (const Triangle& t : m.triangles) {
      brute = std::min(
          brute,
          (ClosestPointOnTriangle(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]) - p)
              .norm());
    }
    EXPECT_NEAR(d.Distance(p), brute, 1e-9);
  }
}

TEST(SurfaceDistance, SummaryPercentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 101; ++i) v.push_back(i);
  const DistanceSummary s = Summarize(v);
  EXPECT_EQ(s.count, 101);
  EXPECT_DOUBLE_EQ(s.median, 51);
  EXPECT_DOUBLE_EQ(s.p90, 91);
  EXPECT_DOUBLE_EQ(s.max, 101);
}

}  // namespace
}  // namespace jointdq

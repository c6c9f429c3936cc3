#include "testing/analytic_meshes.h"

#include <cmath>
#include <cstdint>
#include <random>

namespace jointdq::testing {

ColoredMesh MakeGrid(int nx, int ny, double spacing, Eigen::Vector2d origin,
                     const std::function<Rgb8(double, double)>& color) {
  ColoredMesh mesh;
  mesh.positions.reserve(static_cast<size_t>(nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const double x = origin.x() + i * spacing, y = origin.y() + j * spacing;
      mesh.positions.emplace_back(x, y, 0.0);
      mesh.colors.push_back(color(x, y));
    }
  }
  auto id = [nx](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  mesh.triangles.reserve(static_cast<size_t>(2) * nx * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return mesh;
}

std::function<Rgb8(double, double)> Rectangle(double x0, double x1, double y0, double y1,
                                              Rgb8 inside, Rgb8 outside) {
  constexpr double kEps = 1e-9;
  return [=](double x, double y) {
    const bool in = x >= x0 - kEps && x <= x1 + kEps && y >= y0 - kEps && y <= y1 + kEps;
    return in ? inside : outside;
  };
}

void Transform(ColoredMesh& mesh, const Eigen::Affine3d& transform) {
  for (Eigen::Vector3d& p : mesh.positions) p = transform * p;
}

void Append(ColoredMesh& mesh, const ColoredMesh& other) {
  const auto offset = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), other.positions.begin(), other.positions.end());
  mesh.colors.insert(mesh.colors.end(), other.colors.begin(), other.colors.end());
  if (!mesh.damage.empty() || !other.damage.empty()) {
    mesh.damage.resize(offset, 0.0f);
    if (other.damage.empty()) {
      mesh.damage.resize(mesh.positions.size(), 0.0f);
    } else {
      mesh.damage.insert(mesh.damage.end(), other.damage.begin(), other.damage.end());
    }
  }
  for (Triangle t : other.triangles) {
    for (std::uint32_t& v : t) v += offset;
    mesh.triangles.push_back(t);
  }
}

namespace {

// Uniform in [0, 1) from the raw engine output, identical on every platform.
double Uniform(std::mt19937& rng) { return static_cast<double>(rng()) / 4294967296.0; }

struct Spall {
  double x_center, half_length, width, depth;  // mm; the spall starts at the groove edge
};

}  // namespace

ColoredMesh MakeSampleJointMesh() {
  constexpr double kSpacing = 2.5;     // mm
  constexpr double kHalfGroove = 3.0;  // 6 mm sawcut
  constexpr double kGrooveDepth = 20.0;
  constexpr double kSlabWidth = 72.5;  // each side, beyond the groove
  constexpr double kLength = 500.0;
  std::mt19937 rng(20201);
  const Spall spalls[] = {{140.0, 35.0, 17.5, 8.0}, {365.0, 15.0, 10.0, 4.0}};
  const int nx = static_cast<int>(kLength / kSpacing);
  const int ny = static_cast<int>(kSlabWidth / kSpacing);

  auto slab = [&](double side) {
    // side = +1: slab at y in [3, 75.5]; side = -1: mirrored.
    ColoredMesh s = MakeGrid(nx, ny, kSpacing, {0.0, kHalfGroove}, [&](double x, double y) {
      const double shade = 140 + 30 * Uniform(rng);
      Rgb8 c{static_cast<std::uint8_t>(shade), static_cast<std::uint8_t>(shade),
             static_cast<std::uint8_t>(shade - 5)};
      if (Uniform(rng) < 0.03) c = kBrightGrey;
      // Sun-bleached patches: bright grey concrete that only the paper's R > t rule counts.
      if ((x >= 400 && x <= 430 && y >= 20 && y <= 35) ||
          (x >= 60 && x <= 80 && y >= 40 && y <= 50)) {
        c = kBrightGrey;
      }
      for (const Spall& sp : spalls) {
        const double u = (x - sp.x_center) / sp.half_length;
        const double v = (y - kHalfGroove) / sp.width;
        if (side > 0 && std::abs(u) <= 1.0 && v <= 1.0) {
          // Red as a reconstruction averages it: strong inside, weaker at the rim.
          const double rim = std::max(std::abs(u), v);
          c = rim < 0.8 ? Rgb8{250, 8, 8} : Rgb8{220, 30, 30};
        }
      }
      return c;
    });
    for (Eigen::Vector3d& p : s.positions) {
      for (const Spall& sp : spalls) {
        const double u = (p.x() - sp.x_center) / sp.half_length;
        const double v = (p.y() - kHalfGroove) / sp.width;
        if (side > 0 && std::abs(u) < 1.0 && v < 1.0) {
          p.z() -= sp.depth * (1.0 - u * u) * (1.0 - v);
        }
      }
      p.y() *= side;
    }
    if (side < 0) {
      for (Triangle& t : s.triangles) std::swap(t[1], t[2]);  // keep normals up
    }
    return s;
  };
  ColoredMesh mesh = slab(+1.0);
  Append(mesh, slab(-1.0));

  // Groove: two vertical walls and a dark bottom.
  const int nz = static_cast<int>(kGrooveDepth / kSpacing);
  for (double side : {-1.0, 1.0}) {
    ColoredMesh wall = MakeGrid(nx, nz, kSpacing, {0.0, 0.0}, [](double, double) {
      return Rgb8{60, 60, 58};
    });
    for (Eigen::Vector3d& p : wall.positions) p = {p.x(), side * kHalfGroove, -p.y()};
    Append(mesh, wall);
  }
  ColoredMesh bottom = MakeGrid(nx, 1, kSpacing, {0.0, 0.0}, [](double, double) {
    return Rgb8{35, 35, 35};
  });
  for (Eigen::Vector3d& p : bottom.positions) {
    p = {p.x(), -kHalfGroove + p.y() * (2.0 * kHalfGroove / kSpacing), -kGrooveDepth};
  }
  Append(mesh, bottom);
  return mesh;
}

}  // namespace jointdq::testing

#include "synth/renderer.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "synth/noise.h"

namespace jointdq::synth {
namespace {

// Tests the ray against the two triangles of cell (i, j) over t in [ta, tb].
bool HitCell(const Scene& s, int i, int j, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
             double ta, double tb, RayHit& hit) {
  const size_t v = s.Index(i, j);
  const double z00 = s.z_mm[v], z10 = s.z_mm[v + 1];
  const double z01 = s.z_mm[v + s.nx], z11 = s.z_mm[v + s.nx + 1];
  const double zmax = std::max(std::max(z00, z10), std::max(z01, z11));
  if (o.z() + tb * d.z() > zmax) return false;  // the ray stays above the cell
  const double inv = 1.0 / s.cell_mm;
  const double ax = (o.x() - s.X(i)) * inv, bx = d.x() * inv;
  const double ay = (o.y() - s.Y(j)) * inv, by = d.y() * inv;
  auto g = [&](bool upper, double t) {
    const double pa = upper ? z11 - z01 : z10 - z00;
    const double pb = upper ? z01 - z00 : z11 - z10;
    return o.z() + t * d.z() - (z00 + pa * (ax + bx * t) + pb * (ay + by * t));
  };
  double ts[3] = {ta, tb, tb};
  int n = 2;
  const double hb = bx - by;
  if (hb != 0) {
    const double t_split = -(ax - ay) / hb;
    if (t_split > ta && t_split < tb) {
      ts[1] = t_split;
      ts[2] = tb;
      n = 3;
    }
  }
  for (int k = 0; k + 1 < n; ++k) {
    const double t0 = ts[k], t1 = ts[k + 1];
    const double tm = 0.5 * (t0 + t1);
    const bool upper = (ax + bx * tm) - (ay + by * tm) < 0;  // fy > fx
    const double g0 = g(upper, t0), g1 = g(upper, t1);
    double t;
    if (g0 <= 0) {
      t = t0;
    } else if (g1 <= 0) {
      t = t0 + (t1 - t0) * g0 / (g0 - g1);
    } else {
      continue;
    }
    hit.in_domain = true;
    hit.t = t;
    hit.i = i;
    hit.j = j;
    hit.upper = upper;
    hit.fx = static_cast<float>(std::clamp(ax + bx * t, 0.0, 1.0));
    hit.fy = static_cast<float>(std::clamp(ay + by * t, 0.0, 1.0));
    return true;
  }
  return false;
}

// Walks the cells of tile-aligned range [ta, tb] with a 2D DDA.
bool MarchCells(const Scene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double ta,
                double tb, int i_lo, int i_hi, int j_lo, int j_hi, RayHit& hit) {
  const double inv = 1.0 / s.cell_mm;
  const double tm = ta + 1e-9 * std::max(1.0, std::abs(ta));
  int i =
      std::clamp(static_cast<int>(std::floor((o.x() + tm * d.x() - s.x0_mm) * inv)), i_lo, i_hi);
  int j =
      std::clamp(static_cast<int>(std::floor((o.y() + tm * d.y() - s.y0_mm) * inv)), j_lo, j_hi);
  const int step_i = d.x() > 0 ? 1 : -1, step_j = d.y() > 0 ? 1 : -1;
  const double dtx = d.x() != 0 ? s.cell_mm / std::abs(d.x()) : 1e300;
  const double dty = d.y() != 0 ? s.cell_mm / std::abs(d.y()) : 1e300;
  double tx = d.x() != 0 ? (s.X(i + (step_i > 0)) - o.x()) / d.x() : 1e300;
  double ty = d.y() != 0 ? (s.Y(j + (step_j > 0)) - o.y()) / d.y() : 1e300;
  double t = ta;
  while (t < tb) {
    const double t_next = std::min(std::min(tx, ty), tb);
    if (HitCell(s, i, j, o, d, t, t_next, hit)) return true;
    t = t_next;
    if (tx < ty) {
      i += step_i;
      tx += dtx;
      if (i < i_lo || i > i_hi) break;
    } else {
      j += step_j;
      ty += dty;
      if (j < j_lo || j > j_hi) break;
    }
  }
  return false;
}

inline float Mirror(double u, int n) {
  const double period = 2.0 * (n - 1);
  double m = std::fmod(u, period);
  if (m < 0) m += period;
  if (m > n - 1) m = period - m;
  return static_cast<float>(m);
}

Rgb Bilinear(const std::vector<Rgb>& field, const Scene& s, int i, int j, float fx, float fy) {
  const size_t v = s.Index(i, j);
  return (field[v] * (1 - fx) + field[v + 1] * fx) * (1 - fy) +
         (field[v + s.nx] * (1 - fx) + field[v + s.nx + 1] * fx) * fy;
}

// A marker with its rotation precomputed.
struct MarkerFrame {
  const MarkerSpec* m;
  double cos_a, sin_a;
  double x0, y0, x1, y1;  // bounding box of the paper, world mm
  [[nodiscard]] Eigen::Vector2d ToMarker(double x, double y) const {
    const double dx = x - m->center_mm.x(), dy = y - m->center_mm.y();
    return {(dx * cos_a + dy * sin_a) / m->size_mm + 0.5,
            (dx * sin_a - dy * cos_a) / m->size_mm + 0.5};
  }
};

float MarkerAlbedo(const MarkerFrame& f, double x, double y) {
  const MarkerSpec& m = *f.m;
  const Eigen::Vector2d uv = f.ToMarker(x, y);
  const int n = m.bits_side;
  const double border = 1.0 / n;
  if (uv.x() < -border || uv.x() > 1 + border || uv.y() < -border || uv.y() > 1 + border) {
    return -1.0f;  // off the paper
  }
  constexpr float kWhite = 0.78f, kBlack = 0.035f;
  if (uv.x() < 0 || uv.x() >= 1 || uv.y() < 0 || uv.y() >= 1) return kWhite;
  const int c = std::min(n - 1, static_cast<int>(uv.x() * n));
  const int r = std::min(n - 1, static_cast<int>(uv.y() * n));
  return m.bits[r * n + c] ? kWhite : kBlack;
}

}  // namespace

RayHit CastRay(const Scene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  RayHit none;
  if (d.z() >= -1e-12) return none;
  const double z_top = s.z_max_mm + 1e-3, z_bottom = s.z_min_mm - 1e-3;
  double t0 = std::max(0.0, (z_top - o.z()) / d.z());
  double t1 = (z_bottom - o.z()) / d.z();
  // Clip to the heightfield's box.
  const double xs[2] = {s.x0_mm, s.X(s.nx - 1)}, ys[2] = {s.y0_mm, s.Y(s.ny - 1)};
  for (int axis = 0; axis < 2; ++axis) {
    const double od = axis == 0 ? o.x() : o.y(), dd = axis == 0 ? d.x() : d.y();
    const double lo = axis == 0 ? xs[0] : ys[0], hi = axis == 0 ? xs[1] : ys[1];
    if (dd == 0) {
      if (od < lo || od > hi) return none;
      continue;
    }
    double ta = (lo - od) / dd, tb = (hi - od) / dd;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return none;
  // Coarse DDA over tiles; cells only where the ray dips below a tile's maximum.
  const int T = Scene::kTile;
  const double tile_mm = T * s.cell_mm;
  const double tm = t0 + 1e-9 * std::max(1.0, std::abs(t0));
  int ti = std::clamp(static_cast<int>(std::floor((o.x() + tm * d.x() - s.x0_mm) / tile_mm)), 0,
                      s.ntx - 1);
  int tj = std::clamp(static_cast<int>(std::floor((o.y() + tm * d.y() - s.y0_mm) / tile_mm)), 0,
                      s.nty - 1);
  const int step_i = d.x() > 0 ? 1 : -1, step_j = d.y() > 0 ? 1 : -1;
  const double dtx = d.x() != 0 ? tile_mm / std::abs(d.x()) : 1e300;
  const double dty = d.y() != 0 ? tile_mm / std::abs(d.y()) : 1e300;
  double tx = d.x() != 0 ? (s.x0_mm + (ti + (step_i > 0)) * tile_mm - o.x()) / d.x() : 1e300;
  double ty = d.y() != 0 ? (s.y0_mm + (tj + (step_j > 0)) * tile_mm - o.y()) / d.y() : 1e300;
  double t = t0;
  RayHit hit;
  while (t < t1) {
    const double t_next = std::min(std::min(tx, ty), t1);
    const float tile_max = s.tile_max_mm[static_cast<size_t>(tj) * s.ntx + ti];
    if (o.z() + t_next * d.z() <= tile_max) {
      const int i_lo = ti * T, j_lo = tj * T;
      const int i_hi = std::min(s.nx - 2, i_lo + T - 1), j_hi = std::min(s.ny - 2, j_lo + T - 1);
      if (MarchCells(s, o, d, t, t_next, i_lo, i_hi, j_lo, j_hi, hit)) return hit;
    }
    t = t_next;
    if (tx < ty) {
      ti += step_i;
      tx += dtx;
      if (ti < 0 || ti >= s.ntx) break;
    } else {
      tj += step_j;
      ty += dty;
      if (tj < 0 || tj >= s.nty) break;
    }
  }
  return none;
}

bool HitIsDamage(const Scene& s, const RayHit& hit) {
  if (!hit.in_domain) return false;
  const size_t v = s.Index(hit.i, hit.j);
  const std::uint8_t* l = s.label.data();
  const size_t third = hit.upper ? v + s.nx : v + 1;
  return l[v] == kLabelDamage && l[v + s.nx + 1] == kLabelDamage && l[third] == kLabelDamage;
}

RenderedFrame Render(const Scene& s, const CameraIntrinsics& k, const Pose& cam_from_world) {
  RenderedFrame f;
  f.width = k.width;
  f.height = k.height;
  f.rgb.assign(static_cast<size_t>(k.width) * k.height * 3, 0.0f);
  f.mask.assign(static_cast<size_t>(k.width) * k.height, 0);
  const Pose world_from_cam = cam_from_world.inverse();
  const Eigen::Matrix3d R = world_from_cam.linear();
  const Eigen::Vector3d o = world_from_cam.translation();
  const Lighting& light = s.spec.lighting;
  const bool wet = light.wet;
  const std::uint64_t detail_seed = s.spec.seed * 7 + 5;
  const float detail_amp = s.spec.surface == Surface::kSidewalk ? 0.05f : 0.08f;
  const bool distorted = k.k1 != 0 || k.k2 != 0;
  const Rgb groove_albedo = s.spec.look.base_albedo * (light.wet ? 0.35f : 0.6f);

  // Screen-space bounding boxes of the markers' paper, for antialiasing only there.
  std::vector<MarkerFrame> marker_rects;
  for (const MarkerSpec& m : s.spec.markers) {
    const double r = m.size_mm * 0.5 * (1 + 2.0 / m.bits_side) * 1.4143;
    marker_rects.push_back({&m, std::cos(m.angle_rad), std::sin(m.angle_rad), m.center_mm.x() - r,
                            m.center_mm.y() - r, m.center_mm.x() + r, m.center_mm.y() + r});
  }

  auto shade = [&](const Eigen::Vector3d& d, RayHit& hit_out) -> Rgb {
    RayHit hit = CastRay(s, o, d);
    hit_out = hit;
    Rgb lit;
    Eigen::Vector3d p;
    bool wall = false;
    if (hit.in_domain) {
      p = o + hit.t * d;
      const size_t v = s.Index(hit.i, hit.j);
      const std::uint8_t l00 = s.label[v], l11 = s.label[v + s.nx + 1];
      const std::uint8_t l3 = hit.upper ? s.label[v + s.nx] : s.label[v + 1];
      const bool groove = l00 == kLabelGroove || l11 == kLabelGroove || l3 == kLabelGroove;
      const bool wall =
          groove ||
          ((l00 == kLabelSealant) + (l11 == kLabelSealant) + (l3 == kLabelSealant)) % 3 != 0;
      if (wall) {
        // Sawn faces of the groove span a single cell, so vertex colours cannot shade them:
        // light falls off with depth into the slot (the sky seen from inside it).
        const double depth = std::max(0.0, -p.z());
        const double w = s.spec.groove_width_mm;
        const float ao = static_cast<float>(w / (w + 3.0 * depth));
        lit = groove_albedo.cwiseProduct(light.sky_irradiance * ao +
                                         light.sun_irradiance * (0.25f * ao * ao));
      } else {
        lit = Bilinear(s.lit, s, hit.i, hit.j, hit.fx, hit.fy);
      }
    } else {
      // The slab beyond the heightfield: flat, its texture mirrored from inside.
      const double t = -o.z() / d.z();
      p = o + t * d;
      const float u = Mirror((p.x() - s.x0_mm) / s.cell_mm, s.nx);
      const float v = Mirror((p.y() - s.y0_mm) / s.cell_mm, s.ny);
      const int i = std::min(s.nx - 2, static_cast<int>(u));
      const int j = std::min(s.ny - 2, static_cast<int>(v));
      lit = Bilinear(s.lit, s, i, j, u - i, v - j);
    }
    // Detail finer than the heightfield's cells.
    lit *= 1 + detail_amp * ValueNoise(detail_seed, p.x(), p.y(), 0.3);
    if (wet && hit.in_domain && !wall) {
      const size_t v = s.Index(hit.i, hit.j);
      const double z00 = s.z_mm[v], z10 = s.z_mm[v + 1], z01 = s.z_mm[v + s.nx],
                   z11 = s.z_mm[v + s.nx + 1];
      const double pa = hit.upper ? z11 - z01 : z10 - z00, pb = hit.upper ? z01 - z00 : z11 - z10;
      // The water film smooths the micro relief.
      Eigen::Vector3d n(-0.15 * pa / s.cell_mm, -0.15 * pb / s.cell_mm, 1.0);
      n.normalize();
      const Eigen::Vector3d view = -d.normalized();
      const double cos_v = std::max(0.0, n.dot(view));
      const double fresnel = 0.02 + 0.98 * std::pow(1 - cos_v, 5);
      const Eigen::Vector3d r = 2 * n.dot(view) * n - view;
      const float sun_vis = s.sun_visibility[v] / 255.0f;
      const double glint = std::pow(std::max(0.0, r.dot(light.sun_direction)), 150) * 6 * sun_vis;
      lit += (light.sky_irradiance * static_cast<float>(0.35 * (1.2 - 0.4 * std::max(0.0, r.z()))) +
              light.sun_irradiance * static_cast<float>(glint)) *
             static_cast<float>(fresnel);
    }
    return lit;
  };

#pragma omp parallel for schedule(dynamic, 4)
  for (int row = 0; row < k.height; ++row) {
    for (int col = 0; col < k.width; ++col) {
      const Eigen::Vector2d xy = distorted
                                     ? k.Unproject(Eigen::Vector2d(col, row))
                                     : Eigen::Vector2d((col - k.cx) / k.fx, (row - k.cy) / k.fy);
      const Eigen::Vector3d d = R * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
      RayHit hit;
      Rgb color = shade(d, hit);
      const size_t px = static_cast<size_t>(row) * k.width + col;
      f.mask[px] = HitIsDamage(s, hit) ? 255 : 0;
      // Markers: printed paper, supersampled 4 x 4 on the plane z = 0 for exact edges.
      if (!marker_rects.empty() && d.z() < 0) {
        const double t = -o.z() / d.z();
        const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
        for (const MarkerFrame& mr : marker_rects) {
          constexpr double pad = 3.0;  // mm around the paper
          if (x < mr.x0 - pad || x > mr.x1 + pad || y < mr.y0 - pad || y > mr.y1 + pad) continue;
          // Irradiance of the paper: its vertices hold albedo 1.
          Rgb irradiance = Rgb::Zero();
          if (hit.in_domain) {
            const size_t v = s.Index(hit.i, hit.j);
            irradiance = s.lit[v].cwiseQuotient(s.albedo[v].cwiseMax(1e-3f));
          }
          // Albedo at the pixel's corners: one value means no edge crosses the pixel.
          auto albedo_at = [&](double u, double v) {
            const Eigen::Vector2d sxy = distorted
                                            ? k.Unproject({u, v})
                                            : Eigen::Vector2d((u - k.cx) / k.fx, (v - k.cy) / k.fy);
            const Eigen::Vector3d sd = R * Eigen::Vector3d(sxy.x(), sxy.y(), 1.0);
            const double st = -o.z() / sd.z();
            return MarkerAlbedo(mr, o.x() + st * sd.x(), o.y() + st * sd.y());
          };
          const float a00 = albedo_at(col - 0.5, row - 0.5), a10 = albedo_at(col + 0.5, row - 0.5);
          const float a01 = albedo_at(col - 0.5, row + 0.5), a11 = albedo_at(col + 0.5, row + 0.5);
          Rgb sum = Rgb::Zero();
          int on_paper = 0;
          constexpr int kSub = 4;
          if (a00 >= 0 && a00 == a10 && a00 == a01 && a00 == a11) {
            sum = irradiance * a00 * (kSub * kSub);
            on_paper = kSub * kSub;
          } else if (a00 >= 0 || a10 >= 0 || a01 >= 0 || a11 >= 0 || albedo_at(col, row) >= 0) {
            for (int sy = 0; sy < kSub; ++sy) {
              for (int sx = 0; sx < kSub; ++sx) {
                const float a =
                    albedo_at(col - 0.5 + (sx + 0.5) / kSub, row - 0.5 + (sy + 0.5) / kSub);
                if (a >= 0) {
                  sum += irradiance * a;
                  ++on_paper;
                } else {
                  sum += color;  // the slab around the paper
                }
              }
            }
          }
          if (on_paper > 0) color = sum / (kSub * kSub);
        }
      }
      f.rgb[3 * px + 0] = color.x();
      f.rgb[3 * px + 1] = color.y();
      f.rgb[3 * px + 2] = color.z();
    }
  }
  return f;
}

}  // namespace jointdq::synth

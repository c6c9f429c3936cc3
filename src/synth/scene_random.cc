// Every random choice of a scene, drawn once from the seed.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "synth/markers.h"
#include "synth/random.h"
#include "synth/scene.h"

namespace jointdq::synth {
namespace {

constexpr double kPi = std::numbers::pi;

Rgb FromSrgb(double r, double g, double b) {
  auto lin = [](double c) {
    c /= 255.0;
    return static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  };
  return Rgb(lin(r), lin(g), lin(b));
}

Rgb Jitter(Rng& rng, const Rgb& c, double brightness, double tint) {
  const double k = 1.0 + rng.Uniform(-brightness, brightness);
  const double warm = rng.Uniform(-tint, tint);
  return Rgb(static_cast<float>(c.x() * k * (1 + warm)), static_cast<float>(c.y() * k),
             static_cast<float>(c.z() * k * (1 - warm)));
}

SurfaceLook RandomLook(Rng& rng, Surface surface) {
  SurfaceLook look;
  // Concrete greys from cool to warm (sRGB), darker for weathered roads.
  const Rgb base_choices[] = {FromSrgb(168, 166, 160), FromSrgb(150, 148, 143),
                              FromSrgb(176, 170, 158), FromSrgb(138, 137, 134),
                              FromSrgb(160, 152, 140), FromSrgb(125, 124, 122)};
  look.base_albedo = Jitter(rng, base_choices[rng.UniformInt(0, 5)], 0.12, 0.04);
  look.mottling = static_cast<float>(rng.Uniform(0.08, 0.2));
  look.grain_contrast = static_cast<float>(rng.Uniform(0.14, 0.32));
  look.grain_mm = rng.Uniform(0.8, 1.8);
  look.pore_density = static_cast<float>(rng.Uniform(0.01, 0.06));
  look.weathering = static_cast<float>(rng.Uniform(0.0, 0.5));
  look.coarse_aggregate_mm = rng.Uniform(7, 16);
  switch (surface) {
    case Surface::kSidewalk:
      look.base_albedo *= 1.08f;
      look.grain_contrast *= 0.7f;
      look.weathering *= 0.5f;
      break;
    case Surface::kParking:
      look.scaling_fraction = static_cast<float>(rng.Uniform(0.04, 0.2));
      look.grain_contrast *= 1.2f;
      break;
    case Surface::kJpcp:
      look.tine_spacing_mm = rng.Uniform(13, 26);
      look.tine_width_mm = rng.Uniform(2.5, 3.5);
      look.tine_depth_mm = rng.Uniform(1.5, 3.5);
      look.weathering = static_cast<float>(rng.Uniform(0.2, 0.7));
      look.base_albedo *= 0.92f;
      break;
  }
  // Fresh fracture paste is lighter or darker than the weathered top surface.
  look.spall_paste_albedo = Jitter(rng, look.base_albedo * 0.82f, 0.18, 0.05);
  const Rgb stones[] = {FromSrgb(170, 167, 160), FromSrgb(155, 140, 120), FromSrgb(85, 85, 86),
                        FromSrgb(145, 128, 118), FromSrgb(125, 112, 98),  FromSrgb(190, 186, 178),
                        FromSrgb(110, 111, 109), FromSrgb(140, 132, 120)};
  for (Rgb& c : look.aggregate_palette) c = Jitter(rng, stones[rng.UniformInt(0, 7)], 0.1, 0.05);
  return look;
}

void AddSpalls(Rng& rng, SceneSpec& spec, bool allow_no_damage, double damage_bias) {
  const double x0 = spec.observed_x0_mm, x1 = x0 + spec.observed_length_mm;
  // Damage level: from a nearly sound joint to a badly spalled one.
  const double level = std::pow(rng.Uniform(), damage_bias);
  int num_spalls = static_cast<int>(std::floor(level * level * 7.0 + rng.Uniform(0, 1.5)));
  int num_chips = static_cast<int>(std::floor(rng.Uniform(0, 1) * (3 + 14 * level)));
  if (!allow_no_damage && num_spalls + num_chips == 0) num_spalls = 1;
  if (allow_no_damage && rng.Chance(0.1)) num_spalls = num_chips = 0;
  auto add = [&](double length_lo, double length_hi, double depth_lo, double depth_hi) {
    SpallSpec s;
    // Lengths are log-uniform: many small ones, a few large.
    s.length_mm = length_lo * std::pow(length_hi / length_lo, rng.Uniform());
    const double margin = s.length_mm / 2 + 2;
    if (x1 - x0 <= 2 * margin) return;
    s.x_center_mm = rng.Uniform(x0 + margin, x1 - margin);
    const double max_width = std::min(70.0, 0.55 * s.length_mm + 4.0);
    s.width_mm = rng.Uniform(std::min(4.0, max_width), max_width);
    s.depth_mm = std::min(rng.Uniform(depth_lo, depth_hi), 0.8 * s.width_mm + 2.0);
    s.side = rng.Chance(0.5) ? 1 : -1;
    s.skew = rng.Uniform(-0.5, 0.5);
    s.seed = rng.Seed64();
    spec.spalls.push_back(s);
  };
  for (int k = 0; k < num_spalls; ++k) add(20, 150, 3, 25);
  for (int k = 0; k < num_chips; ++k) add(13, 30, 2, 6);  // ravelled chips along the edge
}

Eigen::Vector2d RandomPoint(Rng& rng, const Box2& box) {
  return {rng.Uniform(box.x0, box.x1), rng.Uniform(box.y0, box.y1)};
}

Polyline RandomWalk(Rng& rng, Eigen::Vector2d p, double heading, double length_mm, double step_mm,
                    double wiggle_rad) {
  Polyline line;
  line.points.push_back(p);
  for (double s = 0; s < length_mm; s += step_mm) {
    heading += rng.Normal(0, wiggle_rad);
    p += step_mm * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    line.points.push_back(p);
  }
  return line;
}

void AddDistractors(Rng& rng, SceneSpec& spec, int extra_stains) {
  const Box2& d = spec.domain;
  const double area_m2 = d.width() * d.height() * 1e-6;
  const SurfaceLook& look = spec.look;
  // Macrofibres on the parking surface: light synthetic fibres, 40-60 mm long, slightly curved.
  if (spec.surface == Surface::kParking) {
    const int n = static_cast<int>(area_m2 * rng.Uniform(80, 250));
    const Rgb fibre = rng.Chance(0.5) ? FromSrgb(215, 212, 200) : FromSrgb(190, 185, 170);
    for (int k = 0; k < n; ++k) {
      Polyline f = RandomWalk(rng, RandomPoint(rng, d), rng.Uniform(0, 2 * kPi),
                              rng.Uniform(35, 60), 5.0, 0.06);
      f.width_mm = rng.Uniform(0.5, 1.1);
      f.depth_mm = -0.25;
      f.albedo = Jitter(rng, fibre, 0.15, 0.02);
      f.opacity = static_cast<float>(rng.Uniform(0.4, 0.95));  // partly embedded in paste
      spec.lines.push_back(std::move(f));
    }
  }
  // Cracks: thin, dark, meandering; some run towards the joint (the paper's false positives).
  const int num_cracks = rng.UniformInt(0, 3);
  for (int k = 0; k < num_cracks; ++k) {
    Polyline c = RandomWalk(rng, RandomPoint(rng, d), rng.Uniform(0, 2 * kPi), rng.Uniform(60, 400),
                            3.0, 0.25);
    c.width_mm = rng.Uniform(0.4, 1.8);
    c.depth_mm = rng.Uniform(0.5, 3.0);
    c.albedo = look.base_albedo * 0.25f;
    c.opacity = static_cast<float>(rng.Uniform(0.6, 1.0));
    spec.lines.push_back(std::move(c));
  }
  // Stains: oil, rust, water marks.
  const int num_stains = rng.UniformInt(0, 4);
  for (int k = 0; k < num_stains; ++k) {
    Blob b;
    b.kind = Blob::Kind::kStain;
    b.center_mm = RandomPoint(rng, d);
    b.radius_mm = rng.Uniform(20, 120);
    b.aspect = rng.Uniform(0.5, 1.0);
    b.angle_rad = rng.Uniform(0, kPi);
    const int tint = rng.UniformInt(0, 2);
    b.albedo = tint == 0   ? FromSrgb(40, 38, 36)
               : tint == 1 ? FromSrgb(118, 96, 78)
                           : FromSrgb(90, 92, 95);
    b.strength = static_cast<float>(rng.Uniform(0.2, 0.7));
    b.seed = rng.Seed64();
    spec.blobs.push_back(b);
  }
  // Dark coarse aggregate showing at the surface, and pebbles, grit and leaves lying on it.
  const int num_dark = static_cast<int>(area_m2 * rng.Uniform(0, 25));
  for (int k = 0; k < num_dark; ++k) {
    Blob b;
    b.kind = Blob::Kind::kDarkAggregate;
    b.center_mm = RandomPoint(rng, d);
    b.radius_mm = rng.Uniform(2, 9);
    b.aspect = rng.Uniform(0.5, 1.0);
    b.angle_rad = rng.Uniform(0, kPi);
    b.albedo = Jitter(rng, FromSrgb(85, 82, 78), 0.3, 0.05);
    b.seed = rng.Seed64();
    spec.blobs.push_back(b);
  }
  const int num_pebbles = static_cast<int>(area_m2 * rng.Uniform(0, 40));
  for (int k = 0; k < num_pebbles; ++k) {
    Blob b;
    b.kind = Blob::Kind::kPebble;
    b.center_mm = RandomPoint(rng, d);
    // Debris gathers near the joint.
    if (rng.Chance(0.4)) b.center_mm.y() = rng.Normal(0, 25);
    b.radius_mm = 0.8 * std::pow(8.0, rng.Uniform());
    b.aspect = rng.Uniform(0.6, 1.0);
    b.angle_rad = rng.Uniform(0, kPi);
    b.height_mm = b.radius_mm * rng.Uniform(0.5, 0.9);
    b.albedo = look.aggregate_palette[rng.UniformInt(0, 4)];
    b.seed = rng.Seed64();
    spec.blobs.push_back(b);
  }
  const int num_leaves = rng.Chance(0.15) ? rng.UniformInt(1, 3) : 0;
  for (int k = 0; k < num_leaves; ++k) {
    Blob b;
    b.kind = Blob::Kind::kLeaf;
    b.center_mm = RandomPoint(rng, d);
    b.radius_mm = rng.Uniform(15, 40);
    b.aspect = rng.Uniform(0.35, 0.6);
    b.angle_rad = rng.Uniform(0, kPi);
    b.height_mm = 0.6;
    b.albedo = Jitter(rng, FromSrgb(95, 70, 45), 0.3, 0.1);
    b.seed = rng.Seed64();
    spec.blobs.push_back(b);
  }
  // Cast shadows of things outside the picture (a pole, a person, a tree).
  if (!spec.lighting.overcast && rng.Chance(0.5)) {
    const int n = rng.UniformInt(1, 2);
    for (int k = 0; k < n; ++k) {
      Blob b;
      b.kind = Blob::Kind::kShadow;
      b.center_mm = RandomPoint(rng, d);
      b.radius_mm = rng.Uniform(60, 350);
      b.aspect = rng.Uniform(0.15, 1.0);
      b.angle_rad = rng.Uniform(0, kPi);
      b.strength = static_cast<float>(rng.Uniform(0.7, 1.0));
      b.seed = rng.Seed64();
      spec.blobs.push_back(b);
    }
  }
  // Extra stains, drawn last so that scenes without them stay exactly as they were. Darker and
  // stronger than the usual ones, of any size, half of them over the joint where damage would be.
  for (int k = 0; k < extra_stains; ++k) {
    Blob b;
    b.kind = Blob::Kind::kStain;
    b.center_mm = RandomPoint(rng, d);
    if (rng.Chance(0.5)) b.center_mm.y() = rng.Normal(0, 60);
    b.radius_mm = 8 * std::pow(20.0, rng.Uniform());  // 8-160 mm
    b.aspect = rng.Uniform(0.4, 1.0);
    b.angle_rad = rng.Uniform(0, kPi);
    const int tint = rng.UniformInt(0, 3);
    b.albedo = tint == 0   ? FromSrgb(30, 29, 28)   // fresh oil
               : tint == 1 ? FromSrgb(118, 92, 70)  // rust
               : tint == 2 ? FromSrgb(70, 72, 75)   // water or old oil
                           : FromSrgb(95, 80, 62);  // mud, tyre marks
    b.albedo = Jitter(rng, b.albedo, 0.2, 0.05);
    b.strength = static_cast<float>(rng.Uniform(0.3, 0.9));
    b.seed = rng.Seed64();
    spec.blobs.push_back(b);
  }
}

Lighting RandomLighting(Rng& rng) {
  Lighting l;
  const double u = rng.Uniform();
  l.overcast = u < 0.35;
  l.wet = rng.Chance(0.2);
  const double elevation = rng.Uniform(20, 75) * kPi / 180;
  const double azimuth = rng.Uniform(0, 2 * kPi);
  l.sun_direction = Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                                    std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  const float warm = static_cast<float>(rng.Uniform(0, 0.12));
  if (l.overcast) {
    l.sun_irradiance = Rgb::Zero();
    const float sky = static_cast<float>(rng.Uniform(1.4, 2.6));
    l.sky_irradiance = Rgb(sky, sky * 1.01f, sky * 1.04f);
  } else {
    const float sun = static_cast<float>(rng.Uniform(2.0, 3.2));
    l.sun_irradiance = Rgb(sun * (1 + warm), sun, sun * (1 - warm));
    const float sky = static_cast<float>(rng.Uniform(0.35, 0.8));
    l.sky_irradiance = Rgb(sky * 0.9f, sky * 0.97f, sky * 1.12f);
  }
  l.shadow_softness_mm = rng.Uniform(0.5, 2.0);
  return l;
}

}  // namespace

void SceneRandomOptions::Check() const {
  if (!(cell_mm > 0)) throw InputError("the scene's cell must be > 0 mm");
  if (num_markers < 0) throw InputError("the marker count must be >= 0");
  if (!(damage_bias > 0)) throw InputError("the damage bias must be > 0");
  if (extra_stains < 0) throw InputError("--extra-stains must be >= 0");
}

SceneSpec RandomSceneSpec(std::uint64_t seed, const SceneRandomOptions& options) {
  options.Check();
  Rng rng(seed);
  SceneSpec spec;
  spec.seed = seed;
  spec.surface = options.surface ? *options.surface : static_cast<Surface>(rng.UniformInt(0, 2));
  spec.domain = options.domain;
  spec.cell_mm = options.cell_mm;
  spec.groove_width_mm = rng.Uniform(3, 10);
  spec.groove_depth_mm = rng.Uniform(30, 50);
  spec.fault_mm = rng.Chance(0.3) ? rng.Uniform(0, 1.0) : 0.0;
  spec.sealant = rng.Chance(0.35);
  spec.sealant_depth_mm = rng.Uniform(3, 9);
  spec.sealant_albedo = rng.Chance(0.7) ? FromSrgb(22, 22, 24) : FromSrgb(80, 78, 74);
  spec.look = RandomLook(rng, spec.surface);
  // A random mixture: another surface's look blended in (texture of one, colour of another).
  if (!options.surface && rng.Chance(0.3)) {
    const SurfaceLook other = RandomLook(rng, static_cast<Surface>(rng.UniformInt(0, 2)));
    spec.look.base_albedo = 0.5f * (spec.look.base_albedo + other.base_albedo);
    spec.look.grain_contrast = other.grain_contrast;
    spec.look.scaling_fraction = std::max(spec.look.scaling_fraction, other.scaling_fraction);
  }
  spec.lighting = RandomLighting(rng);
  if (spec.lighting.wet) spec.look.weathering = std::min(1.0f, spec.look.weathering + 0.2f);
  AddSpalls(rng, spec, options.allow_no_damage, options.damage_bias);

  // Markers beside the joint, clear of the damage, spread along the observed length.
  double clear_mm = spec.groove_width_mm / 2 + 8;
  for (const SpallSpec& s : spec.spalls)
    clear_mm = std::max(clear_mm, spec.groove_width_mm / 2 + s.width_mm + 6);
  clear_mm = std::min(clear_mm, 75.0);
  const int first_id = rng.UniformInt(0, Tag36h11Count() - 1);
  for (int k = 0; k < options.num_markers; ++k) {
    MarkerSpec m;
    m.id = (first_id + 37 * k) % Tag36h11Count();
    m.bits = Tag36h11Bits(m.id);
    m.size_mm = rng.Uniform(30, 45);
    const double half_diag = m.size_mm * 1.25 * 0.7072;  // white border included
    const double t = (k + 0.5) / options.num_markers;
    m.center_mm.x() = spec.observed_x0_mm + t * spec.observed_length_mm + rng.Uniform(-20, 20);
    m.center_mm.y() = (k % 2 ? -1 : 1) * (clear_mm + half_diag + rng.Uniform(0, 15));
    m.angle_rad = rng.Uniform(-0.4, 0.4) + (rng.Chance(0.5) ? kPi : 0.0);
    spec.markers.push_back(m);
  }
  // Spalls must not run under a marker: drop the few that would.
  std::erase_if(spec.spalls, [&](const SpallSpec& s) {
    for (const MarkerSpec& m : spec.markers) {
      const double reach = m.size_mm * 0.9;
      if (std::abs(s.x_center_mm - m.center_mm.x()) < s.length_mm / 2 + reach &&
          s.side * m.center_mm.y() > 0 &&
          std::abs(m.center_mm.y()) - reach < spec.groove_width_mm / 2 + s.width_mm + 2) {
        return true;
      }
    }
    return false;
  });
  AddDistractors(rng, spec, options.extra_stains);
  // Nothing proud of the slab under a marker.
  std::erase_if(spec.blobs, [&](const Blob& b) {
    if (b.kind == Blob::Kind::kShadow || b.kind == Blob::Kind::kStain) return false;
    for (const MarkerSpec& m : spec.markers) {
      if ((b.center_mm - m.center_mm).norm() < m.size_mm + b.radius_mm) return true;
    }
    return std::abs(b.center_mm.y()) < spec.groove_width_mm / 2 + b.radius_mm &&
           b.kind != Blob::Kind::kPebble;
  });

  // All damage lies inside the gt mesh box: the observed length, out to the widest spall.
  double reach_mm = spec.groove_width_mm / 2 + 10;
  for (const SpallSpec& s : spec.spalls)
    reach_mm = std::max(reach_mm, spec.groove_width_mm / 2 + s.width_mm + 10);
  reach_mm = std::max(reach_mm, 3 * spec.dmax_mm);
  spec.mesh_box = Box2{spec.observed_x0_mm - 10, -reach_mm,
                       spec.observed_x0_mm + spec.observed_length_mm + 10, reach_mm};
  return spec;
}

}  // namespace jointdq::synth

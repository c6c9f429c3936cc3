// The synthetic joint scene: two slabs at z = 0 with a sawcut groove along the x axis (world frame
// of docs/architecture.md: x along the joint, y across, z up, mm), spalls at groove edges, surface
// texture, distractors, markers and lighting.
//
// A scene is described by a SceneSpec (every random choice, drawn once from the seed) and built
// into a Scene: a heightfield on a regular vertex grid with per-vertex damage labels and lit
// colour. The heightfield's triangulation (two triangles per cell, split along the diagonal from
// vertex (i, j) to (i + 1, j + 1)) is exactly what the renderer intersects and what gt_mesh.ply
// holds, so masks and mesh agree by construction.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace jointdq::synth {

enum class Surface {
  kSidewalk,  // smooth, light broom finish
  kParking,   // textured, macrofibres, slight scaling
  kJpcp,      // longitudinal tining (grooves across the joint), drag texture
};

[[nodiscard]] std::string_view SurfaceName(Surface s);
[[nodiscard]] std::optional<Surface> ParseSurface(std::string_view name);

// Linear RGB (not sRGB) reflectance or radiance.
using Rgb = Eigen::Vector3f;

// A rectangle of the slab plane, in world mm.
struct Box2 {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  [[nodiscard]] bool Contains(double x, double y) const {
    return x >= x0 && x <= x1 && y >= y0 && y <= y1;
  }
  [[nodiscard]] double width() const { return x1 - x0; }
  [[nodiscard]] double height() const { return y1 - y0; }
};

// One spall or ravelled chip along a groove edge.
struct SpallSpec {
  double x_center_mm = 0;  // along the joint
  double length_mm = 0;    // along x
  double width_mm = 0;     // largest extent from the groove edge into the slab
  double depth_mm = 0;     // largest depth below the slab surface
  int side = 1;            // +1: slab at y > 0, -1: slab at y < 0
  double skew = 0;         // -1..1: where along its length the spall is widest
  std::uint64_t seed = 0;  // outline and fracture noise
};

// A thin line feature (crack, fibre, tine): a polyline of `points` with a width.
struct Polyline {
  std::vector<Eigen::Vector2d> points;  // world mm
  double width_mm = 1.0;
  double depth_mm = 0.0;  // > 0 cuts into the surface, < 0 stands proud
  Rgb albedo = Rgb::Zero();
  float opacity = 1.0f;
};

// A roundish blob (stain, pebble, leaf, dark aggregate, cast shadow).
struct Blob {
  enum class Kind { kStain, kPebble, kLeaf, kDarkAggregate, kShadow };
  Kind kind = Kind::kStain;
  Eigen::Vector2d center_mm = Eigen::Vector2d::Zero();
  double radius_mm = 10;
  double aspect = 1.0;  // y radius / x radius
  double angle_rad = 0;
  double height_mm = 0;  // pebbles and leaves stand proud of the slab
  Rgb albedo = Rgb::Zero();
  float strength = 1.0f;  // stain darkening or shadow opacity, 0..1
  std::uint64_t seed = 0;
};

// A square fiducial lying flat on the slab (z = 0).
struct MarkerSpec {
  int id = 0;
  std::string family = "tag36h11";
  double size_mm = 40;  // side of the black square (the detected corners)
  Eigen::Vector2d center_mm = Eigen::Vector2d::Zero();
  double angle_rad = 0;  // rotation of the marker's x axis from world x
  // The marker image as bits_side x bits_side cells (black border included), row-major from
  // the top-left, 1 = white. The white quiet zone of one cell around it is not included.
  int bits_side = 8;
  std::vector<std::uint8_t> bits;
  // Black-square corners in OpenCV aruco order: top-left, top-right, bottom-right, bottom-left
  // of the marker image, in world mm (z = 0).
  [[nodiscard]] std::array<Eigen::Vector3d, 4> CornersWorld() const;
  // Maps a world point on the slab to marker-image coordinates in [0, 1]^2 of the black square
  // (u right, v down); values outside [0, 1] are off the black square.
  [[nodiscard]] Eigen::Vector2d ToMarker(double x_mm, double y_mm) const;
};

struct Lighting {
  bool overcast = false;
  bool wet = false;
  Eigen::Vector3d sun_direction = Eigen::Vector3d(0.3, 0.2, 0.93);  // unit, towards the sun
  Rgb sun_irradiance = Rgb(2.5f, 2.4f, 2.2f);    // direct sun on a surface facing it
  Rgb sky_irradiance = Rgb(0.6f, 0.65f, 0.75f);  // sky dome on an open horizontal surface
  double shadow_softness_mm = 1.0;
};

struct SurfaceLook {
  Rgb base_albedo = Rgb(0.30f, 0.29f, 0.27f);
  float mottling = 0.10f;  // low-frequency brightness variation, relative
  float grain_contrast = 0.15f;
  double grain_mm = 1.2;  // sand / fine aggregate grain size
  float pore_density = 0.08f;
  double tine_spacing_mm = 19;  // jpcp
  double tine_width_mm = 3;
  double tine_depth_mm = 2.5;
  float scaling_fraction = 0.0f;  // parking: share of the surface with scaled-off paste
  float weathering = 0.0f;        // dirt darkening, 0..1
  Rgb spall_paste_albedo = Rgb(0.33f, 0.32f, 0.30f);
  std::array<Rgb, 5> aggregate_palette{};  // exposed coarse aggregate colours
  double coarse_aggregate_mm = 12;         // typical coarse aggregate size
};

struct SceneSpec {
  std::uint64_t seed = 0;
  Surface surface = Surface::kSidewalk;
  double cell_mm = 0.5;       // heightfield vertex spacing
  Box2 domain;                // extent of the heightfield; outside it the slab is flat (mirrored)
  Box2 mesh_box;              // extent written to gt_mesh.ply: holds all damage
  double observed_x0_mm = 0;  // the observed sawcut: x in [x0, x0 + length]
  double observed_length_mm = 500;
  double dmax_mm = 25;  // maximum aggregate size (JDI denominator)
  double groove_width_mm = 6;
  double groove_depth_mm = 40;  // visible depth of the sawcut
  double fault_mm = 0;          // the y < 0 slab sits this much lower
  bool sealant = false;
  double sealant_depth_mm = 6;  // below the slab surface
  Rgb sealant_albedo = Rgb(0.03f, 0.03f, 0.03f);
  SurfaceLook look;
  std::vector<SpallSpec> spalls;
  std::vector<Polyline> lines;  // cracks, fibres
  std::vector<Blob> blobs;      // stains, debris, dark aggregate, shadows
  std::vector<MarkerSpec> markers;
  Lighting lighting;
};

// Per-vertex class of the heightfield.
enum VertexLabel : std::uint8_t {
  kLabelSlab = 0,
  kLabelDamage = 1,  // inside a spall: the damage the masks and gt_mesh.ply mark red
  kLabelGroove = 2,
  kLabelSealant = 3,
  kLabelMarker = 4,
};

// What a vertex is made of, for colouring.
enum Material : std::uint8_t {
  kMatSlab = 0,
  kMatFracture = 1,  // spall fracture surface (cement paste and sand)
  kMatStone0 = 2,    // exposed coarse aggregate, palette index = material - kMatStone0
  kMatPebble = 10,   // debris on the slab
  kMatLeaf = 11,
  kMatDarkAggregate = 12,
};

struct Scene {
  SceneSpec spec;
  // Vertex grid: vertex (i, j) sits at (x0 + i * cell, y0 + j * cell), 0 <= i < nx, 0 <= j < ny.
  double x0_mm = 0, y0_mm = 0, cell_mm = 0.5;
  int nx = 0, ny = 0;
  std::vector<float> z_mm;                   // nx * ny heights, row j major
  std::vector<std::uint8_t> label;           // VertexLabel per vertex
  std::vector<Rgb> albedo;                   // linear reflectance per vertex
  std::vector<Rgb> lit;                      // albedo x irradiance: what a camera sees, per vertex
  std::vector<std::uint8_t> sun_visibility;  // 0..255 per vertex (specular highlights)
  std::vector<std::uint8_t> material;        // Material per vertex (colour stage)
  float z_min_mm = 0, z_max_mm = 0;
  // Maximum height over tiles of kTile x kTile cells (tile (ti, tj) covers cells
  // [ti * kTile, (ti + 1) * kTile)), for skipping empty space when casting rays.
  static constexpr int kTile = 8;
  int ntx = 0, nty = 0;
  std::vector<float> tile_max_mm;

  [[nodiscard]] size_t Index(int i, int j) const { return static_cast<size_t>(j) * nx + i; }
  [[nodiscard]] double X(int i) const { return x0_mm + i * cell_mm; }
  [[nodiscard]] double Y(int j) const { return y0_mm + j * cell_mm; }
};

// Draws every random choice of a scene from `seed`. `domain` is the heightfield extent (what the
// cameras see); `cell_mm` its vertex spacing.
struct SceneRandomOptions {
  std::optional<Surface> surface;  // empty: random, including mixtures of looks
  Box2 domain;
  double cell_mm = 0.5;
  int num_markers = 0;
  bool allow_no_damage = false;  // dataset samples may show a sound joint
  double damage_bias = 1.0;      // < 1 favours badly damaged joints (damage level^bias)
  int extra_stains = 0;          // more stains (oil, rust, water), half of them across the joint:
                                 // hard negatives for training; 0 leaves the scene unchanged
  void Check() const;            // throws InputError
};
[[nodiscard]] SceneSpec RandomSceneSpec(std::uint64_t seed, const SceneRandomOptions& options);

// Builds heights, labels and colours (parallel; deterministic for any thread count).
[[nodiscard]] Scene BuildScene(const SceneSpec& spec);

// Internal stages of BuildScene, exposed for tests.
void BuildGeometry(Scene& scene);  // z_mm, label
void BuildAlbedo(Scene& scene);    // albedo
void BuildLighting(Scene& scene);  // lit, sun_visibility

}  // namespace jointdq::synth

// Dense surface of the slab-aligned reconstruction: a plane sweep in the slab frame.
//
// After alignment the slab is z = 0 and the cameras look down on it, so the joint's surface is a
// height field z(x, y) seen from above (the synthetic ground truth is one too). For every height
// hypothesis z = h of the sweep, each selected view is warped onto the horizontal plane z = h by
// the homography of that plane (undistorted, downscaled frames); a cell's photo-consistency is
// the mean normalised cross-correlation (window of `window` cells) of the views against their
// mean. The best height per cell is refined by a parabola through the neighbouring hypotheses;
// cells seen by too few views, or whose best correlation is weak, are dropped; a 3x3 median
// removes isolated outliers and small holes are filled from their neighbours; then every hole
// that the surface encloses (a 4-connected patch of missing cells not touching the grid's edge)
// of at most `max_hole_cells` is filled inwards from its rim: bright, textureless aggregate and
// specular patches give no correlation, but the slab is there. The sawcut groove runs across the
// whole grid and is never filled. An edge-preserving (bilateral) smoothing of the heights then
// takes out the sweep's noise of a fraction of a cell, which would otherwise add 3D area to
// every damaged face. The valid cells become a triangle mesh (two triangles per grid square).
//
// Colours and damage: every vertex is projected into every registered frame where a ray march
// over the height field says it is visible; its colour is the per-channel weighted median of
// those views (nearest pixel) (taken from the colour-masked frames when given, so the paper's red
// rule works on the mesh), and its `damage` the weighted mean of the views' damage probabilities
// (multi-view voting). A view's weight is how finely it resolves the surface there, cos(incidence)
// / distance^2: the segmenter finds small spalls in the near, nadir views that it misses from
// afar.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/colored_mesh.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/geometry.h"

namespace jointdq::reconstruct {

struct DenseOptions {
  double cell = 0;  // grid cell in world units; 0: 0.75 x the ground pixel of the frames at 960 px
  double band = 0;  // > 0: keep |y| <= band (the inspected band around the joint)
  double z_step = 0;            // height step of the sweep; 0: cell
  double z_margin = 0;          // added below and above the sparse points' height range; 0: 8 cells
  double max_depth = 0;         // > 0: the sweep goes no deeper than -max_depth
  int sweep_views = 12;         // frames used by the sweep, spread evenly over the registered ones
  int sweep_image_size = 1440;  // longer side of the frames during the sweep, px (never enlarged)
  // NCC window, cells (odd, >= 3); 0: the odd count nearest window_mm / cell, from 5 to 7.
  int window = 0;
  // The automatic window's target width in mm. A window of a fixed number of cells grows with
  // the cell, which follows the camera's height: from 0.6-0.8 m a 7-cell window spans 4-5.5 mm
  // and rounds off the spalls' relief (their 3D area came out 20 % short).
  double window_mm = 3.0;
  // NCC window, cells (odd, >= 3), of the height map that DetectJointLine finds the sawcut
  // groove in; 0: the matching window. Only when it differs from the matching window is a
  // second height map made (from the same sweep). 5 cells measure the groove 0.6-1.8 mm wider
  // than it is from 0.6-0.8 m; 7 cells within 0.2 mm.
  int groove_window = 7;
  int min_views = 3;           // a cell needs this many views inside their pictures
  double min_ncc = 0.1;        // weaker best correlations are dropped
  int fill_passes = 4;         // hole filling: cells with >= 5 valid neighbours, this many passes
  int max_hole_cells = 600;    // then enclosed holes up to this many cells are filled (0: none)
  double smooth_cells = 0.75;  // > 0: edge-preserving smoothing of the heights: spatial sigma
  double smooth_range_cells = 4;  // and height sigma, both in cells (0.36 mm cells: 0.27, 1.5 mm)
  int color_views = 0;            // frames sampled for colours and damage; 0: all registered
  bool color_weight_by_resolution = true;  // views vote by pixels per mm^2 (else equally)
  int threads = 2;

  void Check() const;  // throws InputError
};

struct DenseInput {
  CameraIntrinsics intrinsics;                      // full-resolution frames
  std::vector<std::filesystem::path> frames;        // the frames of the reconstruction
  std::vector<std::optional<Pose>> cam_from_world;  // per frame, aligned world; empty: unused
  std::vector<Eigen::Vector3d> sparse_points;       // aligned world, for the extent and heights
  // Optional, per frame (empty vectors when not given): colour-masked frames and damage
  // probability maps (8- or 16-bit grey), the same size as the frames.
  std::vector<std::filesystem::path> colors;
  std::vector<std::filesystem::path> probability;
};

struct DenseResult {
  ColoredMesh mesh;  // world units; `damage` filled when probability maps were given
  double cell = 0, z_min = 0, z_max = 0, z_step = 0;
  int grid_width = 0, grid_height = 0;  // cells along x and y
  double x0 = 0, y0 = 0;                // world position of cell (0, 0)
  int valid_cells = 0, filled_cells = 0;
  int sweep_views = 0, color_views = 0;
  int window = 0;                         // the NCC window used, cells
  int groove_window = 0;                  // the window of the groove's height map, cells
  std::map<std::string, double> seconds;  // "sweep", "surface", "colors"
  std::string warning;                    // set, with an empty mesh, when nothing matched
  cv::Mat height;  // CV_32F per cell, row = y, column = x; NaN where there is no surface
  cv::Mat score;   // CV_32F best photo-consistency per cell (-2: too few views)
  // CV_32F, like `height`, at `groove_window` cells when that differs from `window`; else empty.
  // DetectJointLine finds the sawcut groove in it.
  cv::Mat groove_height;
};

// The automatic NCC window (DenseOptions::window = 0): the odd number of cells nearest
// window_mm / cell, from 5 to 7 (7 below 0.5 mm cells at 3 mm; fewer than 5 is too noisy).
[[nodiscard]] int AutoWindowCells(double cell, double window_mm);

// Throws InputError when fewer than 2 registered frames or 10 sparse points are given, or a
// colour or probability picture is unreadable or has the wrong size (naming it). When no cell
// is matched well enough the mesh is empty and `warning` says so.
[[nodiscard]] DenseResult BuildDenseSurface(const DenseInput& input, const DenseOptions& options);

// The sawcut groove in the height map (`groove_height` when there is one). In every grid column
// each run of cells lower than depth / 2 below the slab (or missing) between two cells back at slab
// level is a candidate when it is at most `max_width` wide (wider: a spall joins the groove there)
// and either reaches `depth` below the slab or is mostly missing cells, at least depth / 2 wide (a
// deep, narrow groove hides its floor and a wall from most views, often all of it); its point is
// half-way between the rims. A RANSAC line (tolerance 4 cells, one vote per column) through those
// points, refitted by least squares; found when at least 30% of the columns with a candidate
// (and at least 20) agree.
// The groove's cross-section over the agreeing columns then gives its width and centre: the
// offsets across the line where more than half the columns are missing or more than depth / 2
// off the slab (false heights inside a deep groove, at slab level or above it, split it into
// several candidates); the line is moved onto that centre.
struct JointLine {
  bool found = false;
  double slope = 0, offset = 0;  // y = slope * x + offset, world units
  double width = 0;              // the groove's opening at depth / 2 off the slab, world units
  int support = 0, candidates = 0;
};
[[nodiscard]] JointLine DetectJointLine(const DenseResult& dense, double depth, double max_width);

// Fills every 4-connected patch of NaN cells of `height` (CV_32F) that does not touch the grid's
// edge and has at most `max_cells` cells, ring by ring from its rim inwards (each cell the mean
// of its valid 8-neighbours). Returns the number of cells filled.
int FillEnclosedHoles(cv::Mat& height, int max_cells);

// Edge-preserving smoothing of a height map (CV_32F, NaN = no surface): each valid cell becomes
// the mean of the valid cells within 2 sigma, weighted by exp(-d^2 / 2 sigma^2) in distance and
// exp(-dz^2 / 2 range_sigma^2) in height (a bilateral filter), so noise of a fraction of a cell
// is averaged out while a spall's wall, many cells high, stays sharp. Sigmas in cells and
// height units; rows in parallel on `threads`.
void SmoothHeights(cv::Mat& height, double sigma_cells, double range_sigma, int threads = 1);

// A view's vote for the colour and damage of a surface point: pixels per unit area of a
// horizontal surface there, cos(incidence) / distance^2 (up to the focal length squared); 0 when
// the camera is not above the point.
[[nodiscard]] double ViewResolutionWeight(const Eigen::Vector3d& camera_center,
                                          const Eigen::Vector3d& point);

// The value at which the cumulative weight of the (value, weight) samples, sorted by value (in
// place), first exceeds half their total; with equal weights the upper median. Throws
// std::invalid_argument when empty.
[[nodiscard]] std::uint8_t WeightedMedian(std::vector<std::pair<std::uint8_t, double>>& samples);

// Keeps the vertices with |y| <= band (and the triangles between them).
void CropToBand(ColoredMesh& mesh, double band);

// Colour and probability pictures for `frames` in `dir`, matched by file stem (any image
// extension: <stem>.png, .jpg, ...). Throws FileError naming the first frame without one.
[[nodiscard]] std::vector<std::filesystem::path> MatchByStem(
    const std::vector<std::filesystem::path>& frames, const std::filesystem::path& dir,
    const std::string& what);

}  // namespace jointdq::reconstruct

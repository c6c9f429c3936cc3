// Dense surface of the slab-aligned reconstruction, in four steps, one file each:
//   1. plane_sweep.h: a plane sweep in the slab frame gives a height field z(x, y);
//   2. height_map.h: its median, hole filling and smoothing, and the mesh of its valid cells;
//   3. view_fusion.h: each vertex's colour and damage voted by the views that see it;
//   4. joint_line.h: the sawcut groove in the height map (DetectJointLine, run by the caller).
// BuildDenseSurface runs steps 1 to 3 (or BuildDenseGeometry 1-2 and ColorDenseSurface 3). The
// steps' internals are in dense_internal.h.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/colored_mesh.h"
#include "reconstruct/camera_model.h"
#include "reconstruct/geometry.h"
#include "reconstruct/height_map.h"
#include "reconstruct/orientation.h"
#include "reconstruct/plane_sweep.h"
#include "reconstruct/view_fusion.h"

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
  FrameCameras cameras;                             // each frame's camera, full resolution
  std::vector<std::filesystem::path> frames;        // the frames of the reconstruction
  std::vector<std::optional<Pose>> cam_from_world;  // per frame, aligned world; empty: unused
  std::vector<Eigen::Vector3d> sparse_points;       // aligned world, for the extent and heights
  // Optional, per frame (empty vectors when not given): colour-masked frames and damage
  // probability maps (8- or 16-bit grey), the same size as the frames.
  std::vector<std::filesystem::path> colors;
  std::vector<std::filesystem::path> probability;
  // Optional, per frame: how each frame was oriented. The sweep takes the grey of a frame that
  // was written turned (`rewritten`) from its input picture, decoded grey and turned alike, as
  // it would for the same picture read in place: a JPEG decoder's own luma differs from the
  // grey of its colour by a grey level on about a third of the pixels, and the sweep's result
  // with it (docs/reconstruct.md, "Frames held either way up").
  std::vector<FrameOrientation> orientation;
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

// Throws InputError when fewer than 2 registered frames or 10 sparse points are given, or a
// colour or probability picture is unreadable or has the wrong size (naming it). When no cell
// is matched well enough the mesh is empty and `warning` says so.
[[nodiscard]] DenseResult BuildDenseSurface(const DenseInput& input, const DenseOptions& options);

// BuildDenseSurface in two parts, for a caller that keeps only some of the vertices: steps 1-2
// (the mesh, without colours; empty with `warning` set when nothing matched), then step 3 for
// the vertices `keep` marks (one flag per vertex of r.mesh; all when empty). The others stay
// grey, with damage 0. The vertex positions must still be those BuildDenseGeometry made (the
// frame of `input`'s poses and of r.height).
[[nodiscard]] DenseResult BuildDenseGeometry(const DenseInput& input, const DenseOptions& options);
void ColorDenseSurface(const DenseInput& input, const DenseOptions& options,
                       const std::vector<char>& keep, DenseResult& r);

// Colour and probability pictures for `frames` in `dir`, matched by file stem (any image
// extension: <stem>.png, .jpg, ...). Throws FileError naming the first frame without one.
[[nodiscard]] std::vector<std::filesystem::path> MatchByStem(
    const std::vector<std::filesystem::path>& frames, const std::filesystem::path& dir,
    const std::string& what);

}  // namespace jointdq::reconstruct

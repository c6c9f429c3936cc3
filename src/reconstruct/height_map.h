// Step 2 of the dense surface (dense.h): the sweep's height map (plane_sweep.h) cleaned up and
// turned into a mesh.
//
// A 3x3 median removes isolated outliers and small holes are filled from their neighbours; then
// every hole that the surface encloses (a 4-connected patch of missing cells not touching the
// grid's edge) of at most `max_hole_cells` is filled inwards from its rim: bright, textureless
// aggregate and specular patches give no correlation, but the slab is there. The sawcut groove
// runs across the whole grid and is never filled. An edge-preserving (bilateral) smoothing of
// the heights then takes out the sweep's noise of a fraction of a cell, which would otherwise
// add 3D area to every damaged face. The valid cells become a triangle mesh (two triangles per
// grid square).
#pragma once

#include <opencv2/core.hpp>

#include "io/colored_mesh.h"

namespace jointdq::reconstruct {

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

// Keeps the vertices with |y| <= band (and the triangles between them).
void CropToBand(ColoredMesh& mesh, double band);

}  // namespace jointdq::reconstruct

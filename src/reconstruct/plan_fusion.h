// The plan view of the damage (io/plan_map.h): the colour-masked frames fused on the slab plane.
//
// Each cell of a grid over the slab plane is a point at the slab's height on its side of the
// joint. Every view whose picture holds that point votes with the pixel it sees there: for a
// point over sound slab, the slab itself; for a point over a spall's opening, whatever of the
// spall lies behind it along the ray, wall or floor, which the masks paint red too. So the views
// agree on the damage's outline on the plane, where its rim breaks the slab, however well or
// badly the dense surface below it was reconstructed, and a spall a few cells wide keeps its
// size (a mesh face needs all three vertices red; the plan decides a face by its centre).
// The colour of a cell is the per-channel weighted median of its views (as a vertex's), its
// damage the weighted mean probability, each view weighted by how finely it resolves the plane
// there (ViewResolutionWeight).
#pragma once

#include <filesystem>
#include <limits>
#include <vector>

#include "core/camera.h"
#include "io/colored_mesh.h"
#include "io/plan_map.h"

namespace jointdq::reconstruct {

// One frame for the plan: its camera and pose in the mesh's frame (mm), its colour-masked
// picture and, optionally, its damage probability map (8- or 16-bit grey, the same size).
struct PlanView {
  const CameraIntrinsics* camera = nullptr;
  Pose cam_from_world = Pose::Identity();
  std::filesystem::path colors;
  std::filesystem::path probability;  // empty: none (the plan's damage stays empty)
};

struct PlanFusionOptions {
  double cell_mm = 0.5;  // the plan's cell
  // Half the sawcut groove's width (0: none): the slab's height on each side of the joint is
  // the median height of the mesh's vertices more than this plus 2 mm from y = 0.
  double groove_half_width_mm = 0;
  bool weight_by_resolution = true;
  // The stretch along the joint (mm) the plan covers, within the mesh's extent; by default all
  // of it. The JDI's window: the mesh runs as far past it as the frames see.
  double x_from_mm = -std::numeric_limits<double>::infinity();
  double x_to_mm = std::numeric_limits<double>::infinity();
  int threads = 2;
  void Check() const;  // throws InputError
};

// The plan over the mesh's x-y extent (the mesh aligned: x along the joint, y = 0 on it, z up,
// mm), at options.cell_mm, or coarser where its cells times the views would pass 200 M samples
// (the plan's own cell_mm says which). Every view needs its camera. Throws InputError when no
// view is given, the mesh is empty or the plan would pass 20 M cells, FileError naming a colour
// or probability picture that cannot be read or has another size than its camera's frames.
[[nodiscard]] PlanMap FusePlanMap(const std::vector<PlanView>& views, const ColoredMesh& mesh_mm,
                                  const PlanFusionOptions& options);

struct ReconstructResult;

// The plan of a reconstruction over its mesh (mm, as mesh.ply): its registered frames with their
// cameras and poses, the colour-masked pictures in `colors_dir` and the probability maps in
// `probability_dir` matched to them by file stem (no probability folder: no damage in the
// plan), at the dense surface's cell, the groove's measured width kept out of the slab heights,
// from x_from_mm to x_to_mm along the joint (infinite: the mesh's whole length), at `cell_mm`
// (0: the dense surface's cell).
// Throws FileError naming a folder without a frame's picture, and as FusePlanMap.
[[nodiscard]] PlanMap FuseReconstructionPlan(const ReconstructResult& recon,
                                             const std::filesystem::path& colors_dir,
                                             const std::filesystem::path& probability_dir,
                                             const ColoredMesh& mesh_mm, int threads,
                                             double x_from_mm, double x_to_mm, double cell_mm = 0);

}  // namespace jointdq::reconstruct

// jointdq reconstruct (VIDEO | IMAGE_DIR) --out DIR: structure from motion, metric scale, slab
// alignment and the dense surface (docs/reconstruct.md).
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/enum_option.h"
#include "core/error.h"
#include "reconstruct/marker_sizes.h"
#include "reconstruct/reconstruct.h"

namespace jointdq::app {
namespace {

struct ReconstructArgs {
  reconstruct::ReconstructOptions options;
  std::filesystem::path intrinsics;
  std::vector<std::string> marker_sizes;  // ID:MM
  bool exhaustive = false;
  bool no_dense = false;
};

void RunReconstructCommand(ReconstructArgs& args) {
  reconstruct::ReconstructOptions& o = args.options;
  if (!args.intrinsics.empty()) o.intrinsics = reconstruct::ReadIntrinsicsFile(args.intrinsics);
  for (const auto& [id, mm] : reconstruct::ParseMarkerSizes(args.marker_sizes))
    o.marker_mm_by_id[id] = mm;
  if (o.marker_mm > 0 && o.assume_length_mm > 0) {
    throw InputError("give either --marker-mm or --assume-length-mm, not both");
  }
  o.matching.exhaustive = args.exhaustive;
  o.dense = !args.no_dense;
  if (o.quiet) spdlog::set_level(spdlog::level::err);
  const reconstruct::ReconstructResult r = reconstruct::RunReconstruct(o);
  if (o.quiet) return;
  fmt::print("jointdq reconstruct: {}\n", o.input.string());
  fmt::print("  frames      {} of {} registered\n", r.frames_registered, r.frames_in);
  fmt::print("  points      {}, mean reprojection error {:.2f} px\n", r.points,
             r.mean_reprojection_px);
  const auto& cameras = r.cameras.cameras;
  for (size_t c = 0; c < cameras.size(); ++c) {
    int frames = 0;
    for (int f : r.cameras.camera_of_frame) frames += f == static_cast<int>(c);
    const std::string which =
        cameras.size() == 1
            ? "focal      "
            : fmt::format("camera {}    {}x{}, {} frame{}, focal", c + 1, cameras[c].width,
                          cameras[c].height, frames, frames == 1 ? "" : "s");
    fmt::print("  {} {:.1f} px, k1 {:.4f}, k2 {:.4f}\n", which, cameras[c].fx, cameras[c].k1,
               cameras[c].k2);
  }
  if (r.mm_per_unit > 0) {
    fmt::print("  scale       from {} (uncertainty {:.2f} %), outputs in mm\n", r.scale_source,
               100 * r.scale_relative_uncertainty);
  } else {
    fmt::print("  scale       none: outputs are NOT in mm\n");
  }
  fmt::print("  time        {:.1f} s (features {:.1f}, matching {:.1f}, sfm {:.1f}, {})\n",
             r.seconds.at("total"), r.seconds.at("features"), r.seconds.at("matching"),
             r.seconds.at("sfm"), reconstruct::SfmBackendName(o.sfm_backend));
  if (r.mesh_faces > 0) {
    fmt::print("  mesh        {} vertices, {} faces in {:.1f} s\n", r.mesh_vertices, r.mesh_faces,
               r.seconds.at("dense"));
  }
  fmt::print("  wrote       {}/cameras.json, sparse.ply, {}recon.json\n", o.out_dir.string(),
             r.mesh_faces > 0 ? "mesh.ply, " : "");
}

}  // namespace

void AddReconstructCommand(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  reconstruct::ReconstructOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "reconstruct",
      "Reconstruct the joint in 3D from a video or a folder of photos: structure from motion,\n"
      "metric scale from AprilTag markers (or an assumed joint length), and alignment with the\n"
      "slab (x along the joint, y across, z up, slab at z = 0, mm), then the dense surface by a\n"
      "plane sweep. Writes mesh.ply (vertex colours, and `damage` with --probability),\n"
      "cameras.json, sparse.ply and recon.json.");
  cmd->add_option("INPUT", o.input,
                  "A video (keyframes are chosen by sharpness; a portrait video is turned "
                  "upright) or a folder of images in name order (photos held either way up are "
                  "brought to one orientation from their EXIF tags; photos of several phones, "
                  "lenses or zooms get one camera each, by size and EXIF focal length)")
      ->required();
  cmd->add_option("--out", o.out_dir, "Output folder (created if missing)")->required();
  cmd->add_option("--marker-mm", o.marker_mm,
                  "Side in mm of the black square of the AprilTag tag36h11 markers in view");
  cmd->add_option("--marker-size", args->marker_sizes,
                  "ID:MM, the side of one marker id (repeatable; overrides --marker-mm)");
  cmd->add_option("--assume-length-mm", o.assume_length_mm,
                  "Without markers: scale so that the observed joint length is this (mm)");
  cmd->add_option("--intrinsics", args->intrinsics,
                  "Intrinsics of the one camera of all frames: K.txt (3x3 matrix) or JSON with fx, "
                  "fy, cx, cy[, k1, k2] "
                  "(e.g. a scene.json or cameras.json). Without it: each camera's EXIF focal "
                  "length, else a guess, refined in bundle adjustment");
  cmd->add_flag("--refine-intrinsics", o.refine_given_intrinsics,
                "Also refine the focal length and k1, k2 of --intrinsics");
  cmd->add_option("--max-image-size", o.features.max_image_size,
                  "Features are found on frames downscaled to this longer side (px)")
      ->capture_default_str();
  cmd->add_option("--features", o.features.max_features,
                  "SIFT features per frame (sequential matching)")
      ->capture_default_str();
  cmd->add_option("--exhaustive-features", o.exhaustive_features,
                  "SIFT features per frame when every pair is matched")
      ->capture_default_str();
  cmd->add_option("--window", o.matching.window,
                  "Sequential matching: each frame is matched with the next N")
      ->capture_default_str();
  cmd->add_flag("--exhaustive", args->exhaustive,
                "Match every pair of frames (automatic for folders of up to 30 images)");
  cmd->add_option("--keyframes", o.video.max_keyframes, "Keyframes taken from a video")
      ->capture_default_str();
  AddEnumOption(cmd, "--sfm", o.sfm_backend, reconstruct::SfmBackendsByName(),
                "Structure from motion: builtin, or colmap (runs Debian's colmap command line "
                "in DIR/colmap and imports its model)");
  cmd->add_option("--colors", o.colors_dir,
                  "Colour-masked frames (jointdq segment's DIR/colored, <frame stem>.png): the "
                  "mesh's vertex colours come from them, so damage stays red");
  cmd->add_option("--probability", o.probability_dir,
                  "Damage probability maps (jointdq segment's DIR/probability): fused into the "
                  "mesh's per-vertex `damage` (0 to 1) by multi-view voting");
  cmd->add_flag("--no-dense", args->no_dense, "Stop after the sparse model (no mesh.ply)");
  cmd->add_option("--cell-mm", o.dense_options.cell,
                  "Mesh grid spacing (0: 0.75 x the ground pixel of the frames at 960 px)")
      ->capture_default_str();
  cmd->add_option("--band-mm", o.band_mm,
                  "Keep the band |y| <= this around the joint (metric runs; 0: all)")
      ->capture_default_str();
  cmd->add_option("--max-depth-mm", o.max_depth_mm,
                  "Deepest surface searched below the slab (metric runs)")
      ->capture_default_str();
  cmd->add_option("--sweep-views", o.dense_options.sweep_views,
                  "Frames used by the dense plane sweep, spread over the registered ones")
      ->capture_default_str();
  cmd->add_option("--sweep-image-size", o.dense_options.sweep_image_size,
                  "Longer side of the frames during the dense sweep, px (never enlarged)")
      ->capture_default_str();
  cmd->add_option("--ncc-window", o.dense_options.window,
                  "Dense matching window, mesh cells (odd, >= 3; 0: the odd count nearest 3 mm, "
                  "from 5 to 7): larger is smoother on flat concrete and rounder at spall walls")
      ->capture_default_str();
  cmd->add_option("--groove-ncc-window", o.dense_options.groove_window,
                  "Matching window, cells, of the height map the sawcut groove is found and "
                  "measured in (odd, >= 3; 0: the --ncc-window): 5 cells measure it wider")
      ->capture_default_str();
  cmd->add_option("--smooth-cells", o.dense_options.smooth_cells,
                  "Edge-preserving smoothing of the mesh heights, spatial sigma in cells (0: off)")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "Worker threads")->capture_default_str();
  cmd->add_flag("-q,--quiet", o.quiet, "Print nothing on success");
  cmd->callback([args] { RunReconstructCommand(*args); });
}

}  // namespace jointdq::app

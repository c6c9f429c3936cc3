// jointdq quantify MESH: the damage quantification algorithm on a coloured mesh.
#include <fmt/core.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "quantify/quantify.h"
#include "quantify/quantify_json.h"

namespace jointdq::app {
namespace {

struct QuantifyArgs {
  std::filesystem::path mesh;
  std::string rule = "red";
  std::string units = "mm";
  std::optional<double> scale;
  std::filesystem::path out_ply;
  std::filesystem::path json;
  std::vector<double> window_x_mm;
  bool quiet = false;
  quantify::QuantifyOptions options;
};

void CheckOutputPath(const std::filesystem::path& out, const std::filesystem::path& input,
                     const char* option) {
  if (out.empty()) return;
  std::error_code ec;
  if (std::filesystem::equivalent(out, input, ec)) {
    throw InputError(std::string(option) + " " + out.string() +
                     ": would overwrite the input mesh; choose another file name");
  }
  const auto parent = out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent, ec)) {
    throw FileError(out, "cannot write: folder '" + parent.string() + "' does not exist");
  }
}

void PrintSummary(const QuantifyArgs& args, const quantify::QuantifyResult& r) {
  const quantify::QuantifyOptions& o = args.options;
  fmt::print("jointdq quantify: {}\n", args.mesh.string());
  fmt::print("  faces          {} total, {} damaged (rule '{}', threshold {})\n", r.faces_total,
             r.faces_damaged, quantify::DamageRuleName(o.rule), o.threshold);
  fmt::print("  surface area   {:.1f} mm2\n", r.surface_area_mm2);
  if (r.faces_outside_window > 0 || std::isfinite(o.window_x_from) ||
      std::isfinite(o.window_x_to)) {
    fmt::print("  window         x {:g} to {:g} mm; {} faces, {:.1f} mm2 outside, not measured\n",
               o.window_x_from * o.scale_to_mm, o.window_x_to * o.scale_to_mm,
               r.faces_outside_window, r.outside_window_area_mm2);
  }
  fmt::print("  damaged area   {:.1f} mm2 in {} region{}", r.damage_area_mm2, r.regions.size(),
             r.regions.size() == 1 ? "" : "s");
  if (!r.regions.empty()) fmt::print(" (largest {:.1f} mm2)", r.regions.front().area_mm2);
  fmt::print("\n");
  if (o.grow_depth_mm > 0) {
    fmt::print("  of which grown {:.1f} mm2 over the depression (> {:g} mm below the slab)\n",
               r.grown_area_mm2, o.grow_depth_mm);
  }
  fmt::print("  JDI            {:.2f} % (L = {:g} mm, Dmax = {:g} mm)\n", r.jdi_percent,
             o.length_mm, o.dmax_mm);
  fmt::print("  verdict        {} (JDI {} {:g} %)\n",
             r.acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE",
             r.acceptable ? "<" : ">=", o.accept_below_percent);
  if (!r.sweep.empty()) {
    fmt::print("  threshold sweep\n    {:>9}  {:>14}  {:>8}\n", "threshold", "damage mm2", "JDI %");
    for (const quantify::SweepPoint& p : r.sweep) {
      fmt::print("    {:>9}  {:>14.1f}  {:>8.2f}\n", p.threshold, p.damage_area_mm2, p.jdi_percent);
    }
  }
}

void RunQuantify(QuantifyArgs& args) {
  quantify::QuantifyOptions& o = args.options;
  o.rule = *quantify::ParseDamageRule(args.rule);  // CLI11 already restricted the choices
  if (args.scale) {
    if (args.units != "mm") throw InputError("give either --units or --scale, not both");
    o.scale_to_mm = *args.scale;
  } else {
    o.scale_to_mm = args.units == "m" ? 1000.0 : 1.0;
  }
  if (!args.window_x_mm.empty()) {
    if (args.window_x_mm.size() != 2) {
      throw InputError("--window-x-mm takes two numbers FROM,TO (mm along the joint)");
    }
    o.window_x_from = args.window_x_mm[0] / o.scale_to_mm;
    o.window_x_to = args.window_x_mm[1] / o.scale_to_mm;
  }
  o.Check();
  CheckOutputPath(args.out_ply, args.mesh, "--out");
  CheckOutputPath(args.json, args.mesh, "--json");

  const ColoredMesh mesh = ReadMesh(args.mesh);
  const quantify::QuantifyResult result = quantify::Quantify(mesh, o);
  if (!args.out_ply.empty())
    WriteMesh(args.out_ply, quantify::PaintDamageGreen(mesh, result.face_is_damage));
  if (!args.json.empty()) {
    WriteTextFileAtomically(args.json,
                            quantify::QuantifyReportJson(result, o, args.mesh).dump(2) + "\n");
  }
  if (!args.quiet) PrintSummary(args, result);
}

}  // namespace

void AddQuantifyCommand(CLI::App& app) {
  auto args = std::make_shared<QuantifyArgs>();
  CLI::App* cmd =
      app.add_subcommand("quantify",
                         "Measure the damaged area and JDI of a colour-masked mesh (PLY or OBJ).\n"
                         "A face is damage when all three of its vertices are damage-red.");
  cmd->add_option("MESH", args->mesh,
                  "Coloured mesh: PLY (ASCII or binary) or OBJ (vertex colours or texture)")
      ->required();
  cmd->add_option("-t,--threshold", args->options.threshold,
                  "Red threshold t (0-255): a vertex is red when R > t")
      ->capture_default_str();
  cmd->add_option("--rule", args->rule,
                  "red: R > t and max(G,B) < 255 - t; paper: R > t only (also counts bright "
                  "grey concrete); probability: the mesh's fused per-vertex damage probability "
                  ">= --min-probability (meshes from `jointdq reconstruct --probability`)")
      ->check(CLI::IsMember({"red", "paper", "probability"}))
      ->capture_default_str();
  cmd->add_option("--min-probability", args->options.min_probability,
                  "With --rule probability: a vertex is damage when its probability is at least "
                  "this")
      ->capture_default_str();
  cmd->add_option("--units", args->units, "Units of the mesh coordinates")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  cmd->add_option("--scale", args->scale,
                  "Multiplier from mesh coordinates to mm (instead of --units)");
  cmd->add_option("--length-mm", args->options.length_mm, "L: observed sawcut length in mm")
      ->capture_default_str();
  cmd->add_option("--dmax-mm", args->options.dmax_mm, "Dmax: maximum aggregate size in mm")
      ->capture_default_str();
  cmd->add_option("--accept-below", args->options.accept_below_percent,
                  "A joint is acceptable when JDI (%) is below this")
      ->capture_default_str();
  cmd->add_option("--sweep", args->options.sweep_thresholds,
                  "Also report area and JDI at these thresholds, e.g. 190,210,230,250")
      ->delimiter(',');
  cmd->add_option("--groove-width-mm", args->options.groove_width_mm,
                  "Sawcut groove width: faces within half of it from y = 0, and more than 2 mm "
                  "below z = 0 or more than --groove-rim-mm inside its edge, are not damage "
                  "(mesh aligned with x along the joint; 0: none)")
      ->capture_default_str();
  cmd->add_option("--grow-depth-mm", args->options.grow_depth_mm,
                  "Damage grows over the faces connected to it more than this below the slab "
                  "(each side's median height), so a partly masked spall counts whole; keeps "
                  "--grow-groove-margin-mm beyond the groove's half width (not in the paper; "
                  "0: off)")
      ->capture_default_str();
  cmd->add_option("--grow-groove-margin-mm", args->options.grow_groove_margin_mm,
                  "How far beyond the sawcut groove's half width the growth stays")
      ->capture_default_str();
  cmd->add_option("--groove-rim-mm", args->options.groove_rim_mm,
                  "Nearer the joint line than this inside the groove's edge, a face is groove "
                  "at any height (the reconstruction bridges a groove it did not see into)")
      ->capture_default_str();
  cmd->add_option("--groove-margin-mm", args->options.groove_margin_mm,
                  "The groove's exclusion reaches this much beyond each of its measured edges")
      ->capture_default_str();
  cmd->add_option("--groove-max-height-mm", args->options.groove_max_height_mm,
                  "Within --groove-height-margin-mm beyond the groove's half width, a face more "
                  "than this above the slab is groove too: nothing at a sawcut stands above the "
                  "slab, such a ridge is the reconstruction bridging the cut (0: off)")
      ->capture_default_str();
  cmd->add_option("--groove-height-margin-mm", args->options.groove_height_margin_mm,
                  "How far beyond the groove's half width --groove-max-height-mm applies")
      ->capture_default_str();
  cmd->add_option("--window-x-mm", args->window_x_mm,
                  "Measure only the faces between these two x positions, FROM,TO in mm (mesh "
                  "aligned with x along the joint; default: the whole mesh)")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--out", args->out_ply, "Write the mesh with damaged faces green (PLY)");
  cmd->add_option("--json", args->json, "Write the report as JSON");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on success");
  cmd->callback([args] { RunQuantify(*args); });
}

}  // namespace jointdq::app

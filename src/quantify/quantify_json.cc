#include "quantify/quantify_json.h"

#include <cmath>

namespace jointdq::quantify {
namespace {

nlohmann::json Vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

nlohmann::json QuantifyReportJson(const QuantifyResult& result, const QuantifyOptions& options,
                                  const std::filesystem::path& mesh_path) {
  nlohmann::json j;
  j["schema"] = "jointdq.quantify/1";
  j["mesh"] = mesh_path.string();
  j["damage_area_mm2"] = result.damage_area_mm2;
  j["damage_planimetric_area_mm2"] = result.damage_planimetric_area_mm2;
  j["jdi_percent"] = result.jdi_percent;
  j["acceptable"] = result.acceptable;
  j["accept_below_percent"] = options.accept_below_percent;
  j["threshold"] = options.threshold;
  j["rule"] = std::string(DamageRuleName(options.rule));
  j["faces_total"] = result.faces_total;
  j["faces_damaged"] = result.faces_damaged;
  j["surface_area_mm2"] = result.surface_area_mm2;
  j["length_mm"] = options.length_mm;
  j["dmax_mm"] = options.dmax_mm;
  j["scale_to_mm"] = options.scale_to_mm;
  if (options.groove_width_mm > 0) {
    j["groove_excluded"] = {{"width_mm", options.groove_width_mm},
                            {"min_depth_mm", options.groove_min_depth_mm},
                            {"rim_mm", options.groove_rim_mm},
                            {"margin_mm", options.groove_margin_mm},
                            {"max_height_mm", options.groove_max_height_mm},
                            {"height_margin_mm", options.groove_height_margin_mm},
                            {"area_mm2", result.groove_area_mm2},
                            {"red_area_mm2", result.groove_damage_area_mm2}};
  }
  if (std::isfinite(options.window_x_from) || std::isfinite(options.window_x_to)) {
    const auto end = [&](double x) -> nlohmann::json {
      if (std::isfinite(x)) return x * options.scale_to_mm;
      return nullptr;
    };
    j["window"] = {{"x_from_mm", end(options.window_x_from)},
                   {"x_to_mm", end(options.window_x_to)},
                   {"faces_outside", result.faces_outside_window},
                   {"area_outside_mm2", result.outside_window_area_mm2},
                   {"covered_mm", result.window_covered_mm}};
  }
  if (options.grow_depth_mm > 0) {
    j["depression_growth"] = {{"depth_mm", options.grow_depth_mm},
                              {"groove_margin_mm", options.grow_groove_margin_mm},
                              {"area_mm2", result.grown_area_mm2},
                              {"faces", result.faces_grown},
                              {"slab_z_mm", {result.slab_z_mm[0], result.slab_z_mm[1]}}};
  }
  nlohmann::json components = nlohmann::json::array();
  for (size_t i = 0; i < result.regions.size(); ++i) {
    const DamageRegion& r = result.regions[i];
    components.push_back({{"id", i},
                          {"area_mm2", r.area_mm2},
                          {"planimetric_area_mm2", r.planimetric_area_mm2},
                          {"faces", r.num_faces},
                          {"bbox_min_mm", Vec3(r.bbox_min_mm)},
                          {"bbox_max_mm", Vec3(r.bbox_max_mm)}});
  }
  j["components"] = std::move(components);
  if (!options.sweep_thresholds.empty()) {
    nlohmann::json sweep = nlohmann::json::array();
    for (const SweepPoint& p : result.sweep) {
      sweep.push_back({{"threshold", p.threshold},
                       {"damage_area_mm2", p.damage_area_mm2},
                       {"jdi_percent", p.jdi_percent},
                       {"faces_damaged", p.faces_damaged}});
    }
    j["sweep"] = std::move(sweep);
  }
  return j;
}

}  // namespace jointdq::quantify

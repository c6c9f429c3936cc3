#include "pipeline/report_json.h"

#include <fmt/core.h>

#include <cmath>
#include <ctime>
#include <filesystem>

namespace jointdq::pipeline {
namespace {

nlohmann::json JdiJson(const quantify::QuantifyResult& r) {
  return {{"jdi_percent", r.jdi_percent},
          {"damage_area_mm2", r.damage_area_mm2},
          {"damage_planimetric_area_mm2", r.damage_planimetric_area_mm2},
          {"acceptable", r.acceptable},
          {"faces_damaged", r.faces_damaged}};
}

// "jdi": both rules' results, each with the setting it used ("probability": null without a
// fused probability).
nlohmann::json JdiByRuleJson(const ReportInputs& in) {
  const InspectOptions& o = *in.options;
  nlohmann::json j;
  j["red"] = JdiJson(*in.red);
  j["red"]["threshold"] = o.threshold;
  j["red"]["rule"] = std::string(quantify::DamageRuleName(o.rule));
  // Where faces were decided: by the plan view of the damage under their centres, or by their
  // three vertices (the paper); the red rule decided each way is given beside them.
  j["faces_decided_by"] = in.decided_on_plan ? "plan" : "vertices";
  const quantify::QuantifyResult* by_plan = in.decided_on_plan ? in.red : in.other;
  const quantify::QuantifyResult* by_vertices = in.decided_on_plan ? in.other : in.red;
  for (const auto& [key, r] : {std::pair{"plan", by_plan}, std::pair{"vertices", by_vertices}}) {
    if (r) {
      j[key] = JdiJson(*r);
      j[key]["threshold"] = o.threshold;
    } else {
      j[key] = nullptr;
    }
  }
  if (in.fused) {
    j["probability"] = JdiJson(*in.fused);
    j["probability"]["min_probability"] = o.min_probability;
  } else {
    j["probability"] = nullptr;
  }
  return j;
}

nlohmann::json SweepJson(const std::vector<quantify::SweepPoint>& points) {
  nlohmann::json sweep = nlohmann::json::array();
  for (const quantify::SweepPoint& p : points) {
    sweep.push_back({{"threshold", p.threshold},
                     {"jdi_percent", p.jdi_percent},
                     {"damage_area_mm2", p.damage_area_mm2}});
  }
  return sweep;
}

nlohmann::json SpallsJson(const std::vector<quantify::Spall>& list) {
  nlohmann::json spalls = nlohmann::json::array();
  for (const quantify::Spall& s : list) {
    spalls.push_back({{"id", s.id},
                      {"side", s.side},
                      {"x_from_mm", s.x_from_mm},
                      {"x_to_mm", s.x_to_mm},
                      {"length_mm", s.length_mm},
                      {"width_mm", s.width_mm},
                      {"max_depth_mm", s.max_depth_mm},
                      {"area_mm2", s.area_mm2},
                      {"volume_mm3", s.volume_mm3},
                      {"severity", std::string(quantify::SpallSeverityName(s.severity))}});
  }
  return spalls;
}

nlohmann::json SeverityRuleJson(const quantify::SeverityOptions& sv) {
  return {{"low", fmt::format("width <= {:g} mm and depth <= {:g} mm", sv.low_max_width_mm,
                              sv.low_max_depth_mm)},
          {"medium", fmt::format("not low, width <= {:g} mm and length <= {:g} mm",
                                 sv.medium_max_width_mm, sv.medium_max_length_mm)},
          {"high", "otherwise"},
          {"thresholds",
           {{"low_max_width_mm", sv.low_max_width_mm},
            {"low_max_depth_mm", sv.low_max_depth_mm},
            {"medium_max_width_mm", sv.medium_max_width_mm},
            {"medium_max_length_mm", sv.medium_max_length_mm}}},
          {"source",
           "ASTM D5340 'lightly frayed' joint spalling (<= 25 mm wide, <= 13 mm deep); ASTM D6433 "
           "joint spalling width (102 mm) and length (0.6 m) breakpoints. Piece counts, which both "
           "standards also use, are not measured."}};
}

// The sawcut groove's walls and floor, not counted as damage (QuantifyOptions::groove_width_mm).
nlohmann::json GrooveExcludedJson(const ReportInputs& in) {
  const quantify::QuantifyOptions& q = *in.quantify;
  return {{"enabled", in.options->exclude_groove},
          {"width_mm", q.groove_width_mm},
          {"min_depth_mm", q.groove_min_depth_mm},
          {"rim_mm", q.groove_rim_mm},
          {"margin_mm", q.groove_margin_mm},
          {"max_height_mm", q.groove_max_height_mm},
          {"height_margin_mm", q.groove_height_margin_mm},
          {"area_mm2", in.red->groove_area_mm2},
          {"red_area_mm2", in.red->groove_damage_area_mm2}};
}

// The stretch of joint measured (QuantifyOptions::window_x_from / window_x_to).
nlohmann::json WindowJson(const ReportInputs& in) {
  nlohmann::json w = {{"source", in.window ? in.window->source : "whole mesh"},
                      {"faces_outside", in.red->faces_outside_window},
                      {"area_outside_mm2", in.red->outside_window_area_mm2},
                      {"covered_mm", in.red->window_covered_mm}};
  if (in.window && std::isfinite(in.window->x_from_mm) && std::isfinite(in.window->x_to_mm)) {
    w["x_from_mm"] = in.window->x_from_mm;
    w["x_to_mm"] = in.window->x_to_mm;
  } else {
    w["x_from_mm"] = nullptr;
    w["x_to_mm"] = nullptr;
  }
  return w;
}

// Depression growth (QuantifyOptions::grow_depth_mm), for the deciding rule.
nlohmann::json DepressionGrowthJson(const ReportInputs& in,
                                    const quantify::QuantifyResult& decides) {
  const InspectOptions& o = *in.options;
  const quantify::QuantifyOptions& q = *in.quantify;
  nlohmann::json j = {
      {"enabled", q.grow_depth_mm > 0},
      {"depth_mm", o.grow_depth_mm},
      {"groove_margin_mm", q.grow_groove_margin_mm},
      {"area_mm2", decides.grown_area_mm2},
      {"faces", decides.faces_grown},
      {"slab_z_mm", {decides.slab_z_mm[0], decides.slab_z_mm[1]}},
      {"jdi_percent_without", quantify::JdiPercent(decides.damage_area_mm2 - decides.grown_area_mm2,
                                                   o.length_mm, o.dmax_mm)}};
  if (o.grow_depth_mm > 0 && !(q.grow_depth_mm > 0)) {
    j["note"] = "off: no sawcut groove was found to keep the growth off";
  }
  return j;
}

// The reconstruction's frames, camera and timings, per stage and per reconstruct step.
void AddRunFacts(const ReportInputs& in, nlohmann::json& j) {
  j["frames_used"] = in.frames_used;
  j["frames_registered"] = in.recon->frames_registered;
  j["mean_reprojection_error_px"] = in.recon->mean_reprojection_px;
  j["intrinsics_source"] = in.recon->intrinsics_source;
  // How high the phone was: the report warns above ReconstructOptions::max_camera_height_mm.
  j["camera_height_mm"] = {{"median", in.recon->camera_height_median},
                           {"min", in.recon->camera_height_min},
                           {"max", in.recon->camera_height_max}};
  nlohmann::json timings = nlohmann::json::object();
  for (const auto& [stage, s] : in.timings_s) timings[stage] = s;
  j["timings_s"] = std::move(timings);
  if (in.reconstruct_extra.contains("steps")) {
    j["reconstruct_steps_s"] = in.reconstruct_extra["steps"];
  }
  if (const auto it = in.reconstruct_extra.find("segment_beside_s");
      it != in.reconstruct_extra.end() && it->is_number()) {
    // Of the segment and reconstruct timings, the seconds they ran side by side.
    j["segment_beside_reconstruct_s"] = *it;
  }
  if (in.segment_extra.contains("seconds_per_image")) {
    j["segment_seconds_per_frame"] = in.segment_extra["seconds_per_image"];
  }
  j["stages_reused"] = in.stages_reused;
}

nlohmann::json MeshJson(const ReportInputs& in) {
  return {{"vertices", in.mesh->num_vertices()},
          {"faces", in.mesh->num_triangles()},
          {"surface_area_mm2", in.red->surface_area_mm2},
          {"frame",
           "slab: x along the joint, y across (0 on the sawcut), z up (0 on the "
           "slab surface), mm"}};
}

nlohmann::json FilesJson() {
  return {{"report_html", "report.html"},
          {"mesh_glb", "mesh.glb"},
          {"mesh_damage_ply", "mesh_damage.ply"},
          {"mesh_ply", "reconstruction/mesh.ply"},
          {"top_view", "top_view.png"},
          {"colored_frames", "colored"},
          {"masks", "masks"},
          {"probability", "probability"}};
}

}  // namespace

std::string FormatUtcNow(const char* strftime_format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, strftime_format, &tm);
  return buf;
}

nlohmann::json BuildReportJson(const ReportInputs& in) {
  const InspectOptions& o = *in.options;
  const bool by_probability = o.mode == JdiMode::kProbability;
  const quantify::QuantifyResult& decides = by_probability ? *in.fused : *in.red;
  nlohmann::json j;
  j["schema"] = kReportSchema;
  j["schema_version"] = kReportSchemaVersion;
  j["jointdq_version"] = JOINTDQ_VERSION;
  j["created"] = FormatUtcNow("%Y-%m-%dT%H:%M:%SZ");
  j["joint"] = {{"id", o.joint_id}, {"site", o.site}, {"date", in.date}};
  j["input"] = std::filesystem::absolute(o.input).lexically_normal().string();

  j["decided_by"] = JdiModeName(o.mode);
  j["jdi_percent"] = decides.jdi_percent;
  j["damage_area_mm2"] = decides.damage_area_mm2;  // 3D surface area (the paper's; the JDI's)
  j["damage_planimetric_area_mm2"] = decides.damage_planimetric_area_mm2;  // seen from above
  j["acceptable"] = decides.acceptable;
  j["verdict"] = decides.acceptable ? "acceptable" : "not acceptable";
  j["accept_below_percent"] = o.accept_below_percent;
  j["threshold"] = o.threshold;
  j["rule"] = std::string(quantify::DamageRuleName(o.rule));
  j["min_probability"] = o.min_probability;
  j["length_mm"] = o.length_mm;
  j["dmax_mm"] = o.dmax_mm;
  j["scale_source"] = in.recon->scale_source;
  j["scale_uncertainty_percent"] = 100.0 * in.recon->scale_relative_uncertainty;
  j["jdi"] = JdiByRuleJson(in);
  j["sweep"] = SweepJson(in.red->sweep);

  j["spalls"] = SpallsJson(in.spalls->spalls);
  j["specks"] = {{"count", in.spalls->specks},
                 {"area_mm2", in.spalls->specks_area_mm2},
                 {"below_mm2", o.severity.min_area_mm2}};
  j["severity_rule"] = SeverityRuleJson(o.severity);

  j["markers_excluded"] = {{"markers", in.recon->markers.size()},
                           {"scale", o.marker_exclusion_scale},
                           {"area_mm2", in.red->excluded_area_mm2}};
  j["groove_excluded"] = GrooveExcludedJson(in);
  j["window"] = WindowJson(in);
  j["depression_growth"] = DepressionGrowthJson(in, decides);
  AddRunFacts(in, j);
  j["mesh"] = MeshJson(in);
  j["files"] = FilesJson();
  j["warnings"] = in.warnings;
  return j;
}

}  // namespace jointdq::pipeline

#include "app/run_output.h"

#include <fmt/core.h>

namespace jointdq::app {

void PrintInspection(const pipeline::InspectResult& r, const pipeline::InspectOptions& o) {
  fmt::print("jointdq run: {}\n", r.input.string());
  if (!r.joint_id.empty()) {
    fmt::print("  joint        {}{}{}, {}\n", r.joint_id, r.site.empty() ? "" : " at ", r.site,
               r.date);
  }
  fmt::print("  verdict      {} (JDI {:.2f} % {} {:g} %, decided by the {} JDI)\n",
             r.decided.acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE", r.decided.jdi_percent,
             r.decided.acceptable ? "<" : ">=", o.accept_below_percent,
             pipeline::JdiModeName(r.decided_by));
  fmt::print("  JDI red      {:.2f} % ({:.0f} mm2 at threshold {})\n", r.red.jdi_percent,
             r.red.damage_area_mm2, o.threshold);
  if (r.fused) {
    fmt::print("  JDI fused    {:.2f} % ({:.0f} mm2 at probability >= {:g})\n",
               r.fused->jdi_percent, r.fused->damage_area_mm2, o.min_probability);
  }
  fmt::print("  scale        {} (uncertainty {:.2f} %)\n", r.scale_source,
             r.scale_uncertainty_percent);
  fmt::print("  frames       {} of {} registered\n", r.frames_registered, r.frames_used);
  fmt::print("  spalls       {}\n", r.spalls.size());
  if (!r.spalls.empty()) {
    fmt::print("    {:>3} {:>5} {:>10} {:>9} {:>9} {:>10} {:>11} {:>8}\n", "id", "side",
               "length mm", "width mm", "depth mm", "area mm2", "volume mm3", "severity");
    for (const quantify::Spall& s : r.spalls) {
      fmt::print("    {:>3} {:>5} {:>10.1f} {:>9.1f} {:>9.1f} {:>10.1f} {:>11.0f} {:>8}\n", s.id,
                 s.side, s.length_mm, s.width_mm, s.max_depth_mm, s.area_mm2, s.volume_mm3,
                 quantify::SpallSeverityName(s.severity));
    }
  }
  std::string times;
  for (const char* stage : {"frames", "segment", "reconstruct", "quantify", "report"}) {
    if (const auto it = r.timings_s.find(stage); it != r.timings_s.end()) {
      times += fmt::format("{} {:.1f}, ", stage, it->second);
    }
  }
  if (times.size() >= 2) times.resize(times.size() - 2);  // the last ", "
  if (r.segment_beside_reconstruct_s > 0) {
    times += fmt::format("; segment beside reconstruct for {:.1f}", r.segment_beside_reconstruct_s);
  }
  fmt::print("  time         {:.1f} s ({})\n", r.timings_s.at("total"), times);
  if (!r.stages_reused.empty()) {
    fmt::print("  this run     {:.1f} s\n", r.run_wall_s);
    std::string reused;
    for (const auto& s : r.stages_reused) reused += (reused.empty() ? "" : ", ") + s;
    fmt::print("  reused       {} (finished earlier; --force re-runs them)\n", reused);
  }
  for (const auto& w : r.warnings) fmt::print("  warning      {}\n", w);
  fmt::print("  report       {}\n", r.report_html.string());
  if (r.recorded_in_history) fmt::print("  history      {}\n", r.history_db.string());
}

int PrintBatchSummary(const std::string& title, const std::vector<BatchSummaryRow>& rows) {
  int failed = 0;
  for (const BatchSummaryRow& r : rows) failed += r.jdi_percent ? 0 : 1;
  fmt::print("{}: {} joints, {} failed\n", title, rows.size(), failed);
  fmt::print("  {:>4}  {:<16}  {:>7}  {:<14}  {}\n", "line", "joint", "JDI %", "verdict",
             "input / error");
  for (const BatchSummaryRow& r : rows) {
    if (r.jdi_percent) {
      fmt::print("  {:>4}  {:<16}  {:>7.2f}  {:<14}  {}\n", r.line, r.joint_id, *r.jdi_percent,
                 r.acceptable ? "acceptable" : "NOT acceptable", r.input);
    } else {
      fmt::print("  {:>4}  {:<16}  {:>7}  {:<14}  {}\n", r.line, r.joint_id, "-", "FAILED",
                 r.error);
    }
  }
  return failed;
}

}  // namespace jointdq::app

#include "report/report_html.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <tuple>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "report/base64.h"
#include "report/embedded_web.h"

namespace jointdq::report {
namespace {

using nlohmann::json;

// The member `key` of `j` when `j` is an object that has it and it is not null.
const json* Get(const json& j, std::string_view key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

std::optional<double> Number(const json& j, std::string_view key) {
  const json* v = Get(j, key);
  if (!v || !v->is_number()) return std::nullopt;
  const double d = v->get<double>();
  return std::isfinite(d) ? std::optional(d) : std::nullopt;
}

std::optional<bool> Bool(const json& j, std::string_view key) {
  const json* v = Get(j, key);
  return v && v->is_boolean() ? std::optional(v->get<bool>()) : std::nullopt;
}

std::string Fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

// Any JSON value as display text (not yet escaped): strings as they are, numbers compact.
std::string Text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4g", v.get<double>());
    return buf;
  }
  if (v.is_null()) return "";
  return v.dump(-1, ' ', false, json::error_handler_t::replace);
}

// The escaped text of j[key], or `missing` (already HTML) when absent.
std::string Field(const json& j, std::string_view key, std::string_view missing = "&ndash;") {
  const json* v = Get(j, key);
  return v ? EscapeHtml(Text(*v)) : std::string(missing);
}

// The escaped number j[key] with `decimals` and a unit, or an en dash.
std::string Measure(const json& j, std::string_view key, int decimals, std::string_view unit) {
  const std::optional<double> v = Number(j, key);
  if (!v) return "&ndash;";
  std::string s = Fixed(*v, decimals);
  if (!unit.empty()) (s += "&nbsp;") += unit;
  return s;
}

// A script's text made safe inside <script>...</script>: no "</script" can end it early.
std::string ScriptText(std::string_view js) {
  std::string out;
  out.reserve(js.size());
  for (size_t i = 0; i < js.size(); ++i) {
    if (js[i] == '<' && i + 1 < js.size() && js[i + 1] == '/' && i + 8 <= js.size()) {
      std::string tag(js.substr(i + 2, 6));
      for (char& c : tag) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (tag == "script") {
        out += "<\\/";
        ++i;
        continue;
      }
    }
    out += js[i];
  }
  return out;
}

void CheckMime(const ReportImage& image) {
  if (image.mime != "image/png" && image.mime != "image/jpeg" && image.mime != "image/webp") {
    throw InputError("report.html: image '" + image.caption + "' has unsupported MIME type '" +
                     image.mime + "' (png, jpeg or webp)");
  }
}

std::string ImageTag(const ReportImage& image, std::string_view css_class) {
  std::string out = "<img class=\"";
  out += css_class;
  out += "\" alt=\"";
  out += EscapeHtml(image.caption);
  out += "\" src=\"data:";
  out += image.mime;
  out += ";base64,";
  out += Base64Encode(image.bytes);
  out += "\">";
  return out;
}

void AppendHeader(std::string& h, const json& report) {
  const json empty = json::object();
  const json* joint_ptr = Get(report, "joint");
  const json& joint = joint_ptr ? *joint_ptr : empty;
  h += "<header>\n<h1>Joint inspection report";
  if (Get(joint, "id")) h += " &mdash; joint " + Field(joint, "id");
  h += "</h1>\n<p class=\"subtitle\">";
  std::string sep;
  for (const char* key : {"site", "date"}) {
    if (Get(joint, key)) {
      h += sep + Field(joint, key);
      sep = " &middot; ";
    }
  }
  if (Get(report, "created")) h += sep + "report created " + Field(report, "created");
  h += "</p>\n</header>\n";

  // The verdict.
  const std::optional<bool> acceptable = Bool(report, "acceptable");
  const std::optional<double> limit = Number(report, "accept_below_percent");
  const std::string limit_text = limit ? Fixed(*limit, 1) + "&nbsp;%" : "the limit";
  h += "<section id=\"verdict\" class=\"verdict ";
  h += !acceptable ? "unknown" : *acceptable ? "ok" : "bad";
  h += "\">\n<span class=\"word\">";
  h += !acceptable ? "NO VERDICT" : *acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE";
  h += "</span>\n<span class=\"jdi\">JDI " + Measure(report, "jdi_percent", 2, "%") + "</span>\n";
  h += "<span>";
  if (acceptable) h += (*acceptable ? "below " : "not below ") + limit_text;
  h += "</span>\n</section>\n";

  // The facts behind it.
  h += "<table class=\"facts\">\n";
  const auto row = [&](std::string_view name, const std::string& value) {
    h += "<tr><th>";
    h += name;
    h += "</th><td>" + value + "</td></tr>\n";
  };
  row("Joint Damage Index", Measure(report, "jdi_percent", 2, "%"));
  row("Damaged area (3D surface, the JDI's)", Measure(report, "damage_area_mm2", 1, "mm&sup2;"));
  // Seen from above, the plan view of the damage (report.json "jdi"."plan": the colour-masked
  // frames fused on the slab plane) tracks the truth best (docs/validation.md); the deciding
  // faces' own figure beside it.
  const json* jdi_by = Get(report, "jdi");
  const json* plan = jdi_by ? Get(*jdi_by, "plan") : nullptr;
  if (plan && plan->is_object() && Number(*plan, "damage_planimetric_area_mm2")) {
    row("Damaged area seen from above",
        Measure(*plan, "damage_planimetric_area_mm2", 1, "mm&sup2;") +
            " on the views' plan (the JDI's faces: " +
            Measure(report, "damage_planimetric_area_mm2", 1, "mm&sup2;") + ")");
  } else {
    row("Damaged area seen from above",
        Measure(report, "damage_planimetric_area_mm2", 1, "mm&sup2;"));
  }
  if (jdi_by && Get(*jdi_by, "faces_decided_by")) {
    row("Faces decided by", Field(*jdi_by, "faces_decided_by") == "plan"
                                ? "the views' plan under each face's centre"
                                : "their three vertices' colours (the paper)");
  }
  row("Decided by", Field(report, "decided_by"));
  row("Acceptance", "JDI &lt; " + limit_text);
  {
    std::string rule = Field(report, "rule");
    if (Get(report, "threshold")) rule += ", threshold " + Field(report, "threshold");
    row("Damage colour rule", rule);
  }
  row("Joint length L", Measure(report, "length_mm", 0, "mm"));
  // The stretch of joint that L stands for (report.json "window").
  if (const json* window = Get(report, "window")) {
    std::string stretch;
    if (Number(*window, "x_from_mm") && Number(*window, "x_to_mm")) {
      stretch = "x " + Measure(*window, "x_from_mm", 0, "mm") + " to " +
                Measure(*window, "x_to_mm", 0, "mm") + ", placed by " + Field(*window, "source");
      if (Number(*window, "area_outside_mm2")) {
        stretch += "; " + Measure(*window, "area_outside_mm2", 0, "mm&sup2;") +
                   " of surface beyond it not counted";
      }
    } else {
      stretch = "the whole mesh";
    }
    row("Measured stretch", stretch);
  }
  row("Max. aggregate size Dmax", Measure(report, "dmax_mm", 0, "mm"));
  {
    std::string scale = Field(report, "scale_source");
    if (Number(report, "scale_uncertainty_percent")) {
      scale += " (&plusmn;&nbsp;" + Measure(report, "scale_uncertainty_percent", 1, "%") + ")";
    }
    row("Scale from", scale);
  }
  if (Get(report, "input")) row("Input", Field(report, "input"));
  if (Get(report, "jointdq_version")) row("jointdq version", Field(report, "jointdq_version"));
  h += "</table>\n";

  // Every JDI the report computed (the red-colour rule, the damage probability, ...).
  const json* jdi = Get(report, "jdi");
  if (jdi && jdi->is_object() && !jdi->empty()) {
    h += "<table id=\"jdi-table\">\n<tr><th>method</th><th class=\"num\">JDI</th>"
         "<th class=\"num\">damaged area</th><th>verdict</th><th>parameters</th></tr>\n";
    for (const auto& [method, entry] : jdi->items()) {
      if (!entry.is_object() && !entry.is_null()) continue;  // "faces_decided_by"
      std::string parameters, sep2;
      if (entry.is_object()) {
        for (const auto& [key, value] : entry.items()) {
          if (key == "jdi_percent" || key == "damage_area_mm2" || key == "acceptable") continue;
          parameters += sep2 + EscapeHtml(key) + " = " + EscapeHtml(Text(value));
          sep2 = ", ";
        }
      }
      const std::optional<bool> ok = Bool(entry, "acceptable");
      h += "<tr><td>" + EscapeHtml(method) + "</td><td class=\"num\">" +
           Measure(entry, "jdi_percent", 2, "%") + "</td><td class=\"num\">" +
           Measure(entry, "damage_area_mm2", 1, "mm&sup2;") + "</td><td>" +
           (!ok   ? "&ndash;"
            : *ok ? "acceptable"
                  : "not acceptable") +
           "</td><td>" + parameters + "</td></tr>\n";
    }
    h += "</table>\n";
  }
}

void AppendWarnings(std::string& h, const json& report) {
  const json* warnings = Get(report, "warnings");
  if (!warnings || !warnings->is_array() || warnings->empty()) return;
  h += "<section id=\"warnings\" class=\"warnings\">\n<strong>Warnings</strong>\n<ul>\n";
  for (const json& w : *warnings) h += "<li>" + EscapeHtml(Text(w)) + "</li>\n";
  h += "</ul>\n</section>\n";
}

void AppendTopView(std::string& h, const ReportAssets& assets) {
  h += "<section id=\"top-view\">\n<h2>Top view</h2>\n";
  if (assets.top_view.bytes.empty()) {
    h += "<p class=\"note\">No top view in this report.</p>\n";
  } else {
    h +=
        "<figure>" + ImageTag(assets.top_view, "top-view") + "<figcaption>" +
        EscapeHtml(assets.top_view.caption.empty() ? "The joint from above; damaged faces in green."
                                                   : assets.top_view.caption) +
        "</figcaption></figure>\n";
  }
  h += "</section>\n";
}

void AppendViewer(std::string& h, const json& report, const ReportAssets& assets) {
  h += "<section id=\"mesh-3d\">\n<h2>3D view</h2>\n";
  if (assets.viewer_glb.empty()) {
    h += "<p class=\"note\">No 3D mesh in this report.</p>\n</section>\n";
    return;
  }
  h += "<p class=\"viewer-controls note\">Drag to rotate, right-drag to pan, scroll to zoom. "
       "<label><input type=\"checkbox\" id=\"viewer-shaded\"> shaded relief</label></p>\n"
       "<div id=\"viewer\"></div>\n";
  if (const json* mesh = Get(report, "mesh")) {
    h += "<p class=\"note\">Reconstructed mesh: " + Field(*mesh, "vertices") + " vertices, " +
         Field(*mesh, "faces") + " faces, surface " +
         Measure(*mesh, "surface_area_mm2", 0, "mm&sup2;") +
         " (the 3D view may show a "
         "simplified copy).</p>\n";
  }
  h += "<script type=\"application/octet-stream\" id=\"mesh-glb\">\n";
  h += Base64Encode(assets.viewer_glb);
  h += "\n</script>\n</section>\n";
}

void AppendSweep(std::string& h, const json& report) {
  h += "<section id=\"sweep\">\n<h2>Threshold sweep</h2>\n"
       "<figure id=\"sweep-chart\" class=\"chart\" data-chart=\"pending\"><canvas></canvas>"
       "</figure>\n<p class=\"note\">JDI against the red threshold t of the damage colour rule "
       "(the paper's Fig. 12), with the acceptance limit.</p>\n";
  const json* sweep = Get(report, "sweep");
  if (sweep && sweep->is_array() && !sweep->empty()) {
    h += "<details><summary>Sweep values</summary>\n<table id=\"sweep-table\">\n"
         "<tr><th class=\"num\">threshold</th><th class=\"num\">JDI</th>"
         "<th class=\"num\">damaged area</th></tr>\n";
    for (const json& p : *sweep) {
      h += "<tr><td class=\"num\">" + Field(p, "threshold") + "</td><td class=\"num\">" +
           Measure(p, "jdi_percent", 2, "%") + "</td><td class=\"num\">" +
           Measure(p, "damage_area_mm2", 1, "mm&sup2;") + "</td></tr>\n";
    }
    h += "</table>\n</details>\n";
  }
  h += "</section>\n";
}

void AppendSpalls(std::string& h, const json& report) {
  h += "<section id=\"spalls\">\n<h2>Damaged regions</h2>\n";
  const json* spalls = Get(report, "spalls");
  if (!spalls || !spalls->is_array() || spalls->empty()) {
    h += "<p class=\"note\">No damaged regions.</p>\n";
  } else {
    h += "<table id=\"spall-table\">\n<tr><th>#</th><th>side</th><th class=\"num\">x from</th>"
         "<th class=\"num\">x to</th><th class=\"num\">length</th><th class=\"num\">width</th>"
         "<th class=\"num\">max. depth</th><th class=\"num\">area</th>"
         "<th class=\"num\">volume</th><th>severity</th></tr>\n";
    for (const json& s : *spalls) {
      h += "<tr><td>" + Field(s, "id") + "</td><td>" + Field(s, "side") + "</td>";
      for (const auto& [key, decimals, unit] : {std::tuple{"x_from_mm", 1, "mm"},
                                                {"x_to_mm", 1, "mm"},
                                                {"length_mm", 1, "mm"},
                                                {"width_mm", 1, "mm"},
                                                {"max_depth_mm", 1, "mm"},
                                                {"area_mm2", 1, "mm&sup2;"},
                                                {"volume_mm3", 0, "mm&sup3;"}}) {
        h += "<td class=\"num\">" + Measure(s, key, decimals, unit) + "</td>";
      }
      h += "<td>" + Field(s, "severity") + "</td></tr>\n";
    }
    h += "</table>\n";
  }
  if (const json* rule = Get(report, "severity_rule"); rule && rule->is_object()) {
    h += "<p class=\"note\">Severity: ";
    std::string sep;
    for (const char* level : {"low", "medium", "high"}) {
      if (Get(*rule, level)) {
        h += sep + "<strong>" + level + "</strong> " + Field(*rule, level);
        sep = "; ";
      }
    }
    if (Get(*rule, "source")) h += " (" + Field(*rule, "source") + ")";
    h += "</p>\n";
  }
  h += "</section>\n";
}

void AppendFrames(std::string& h, const ReportAssets& assets) {
  h += "<section id=\"frames\">\n<h2>Colour-masked frames</h2>\n";
  if (assets.frames.empty()) {
    h += "<p class=\"note\">No frames in this report.</p>\n";
  } else {
    h += "<div class=\"frames\">\n";
    for (const ReportImage& frame : assets.frames) {
      h += "<figure>" + ImageTag(frame, "frame") + "<figcaption>" + EscapeHtml(frame.caption) +
           "</figcaption></figure>\n";
    }
    h += "</div>\n";
  }
  h += "</section>\n";
}

// The keys of timings_s in pipeline order, then other stages by name, "total" last (web/report.js
// orders its chart the same way).
std::vector<std::string> StagesInPipelineOrder(const json& timings) {
  static constexpr std::array<std::string_view, 5> kOrder = {"frames", "segment", "reconstruct",
                                                             "quantify", "report"};
  const auto rank = [](const std::string& stage) {
    if (stage == "total") return kOrder.size() + 1;
    return static_cast<size_t>(std::find(kOrder.begin(), kOrder.end(), stage) - kOrder.begin());
  };
  std::vector<std::string> stages;
  for (const auto& [stage, seconds] : timings.items()) stages.push_back(stage);
  std::stable_sort(stages.begin(), stages.end(),
                   [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
  return stages;
}

void AppendProcessing(std::string& h, const json& report) {
  h += "<section id=\"processing\">\n<h2>Processing</h2>\n<table class=\"facts\">\n";
  h += "<tr><th>Frames used</th><td>" + Field(report, "frames_used") + "</td></tr>\n";
  h += "<tr><th>Frames registered</th><td>" + Field(report, "frames_registered") + "</td></tr>\n";
  if (const json* height = Get(report, "camera_height_mm")) {
    const std::optional<double> median = Number(*height, "median");
    const std::optional<double> low = Number(*height, "min"), high = Number(*height, "max");
    if (median && low && high) {
      h += "<tr><th>Camera height above the slab</th><td class=\"num\">" + Fixed(*median, 0) +
           "&nbsp;mm (" + Fixed(*low, 0) + "&ndash;" + Fixed(*high, 0) + ")</td></tr>\n";
    }
  }
  const json* timings = Get(report, "timings_s");
  if (timings && timings->is_object()) {
    for (const std::string& stage : StagesInPipelineOrder(*timings)) {
      const json& seconds = (*timings)[stage];
      h += "<tr><th>" + EscapeHtml(stage) + "</th><td class=\"num\">" +
           (seconds.is_number() ? Fixed(seconds.get<double>(), 1) + "&nbsp;s"
                                : EscapeHtml(Text(seconds))) +
           "</td></tr>\n";
    }
  }
  h += "</table>\n<figure id=\"timings-chart\" class=\"chart small\" data-chart=\"pending\">"
       "<canvas></canvas><figcaption>Time per stage.</figcaption></figure>\n";
  const json* files = Get(report, "files");
  if (files && files->is_object() && !files->empty()) {
    h += "<p>Files beside this report:</p>\n<ul>\n";
    for (const auto& [what, name] : files->items()) {
      const std::string text = EscapeHtml(Text(name));
      // Links only to plain relative names (no scheme such as javascript:).
      const bool linkable = name.is_string() && text.find(':') == std::string::npos;
      h += "<li>" + EscapeHtml(what) + ": " +
           (linkable ? "<a href=\"" + text + "\">" + text + "</a>" : text) + "</li>\n";
    }
    h += "</ul>\n";
  }
  h += "</section>\n";
}

}  // namespace

std::string EscapeHtml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string JsonForScriptBlock(const nlohmann::json& report) {
  const std::string dumped = report.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string out;
  out.reserve(dumped.size());
  // '<', '>' and '&' only occur inside JSON strings, where \u escapes mean the same.
  for (char c : dumped) {
    switch (c) {
      case '<':
        out += "\\u003c";
        break;
      case '>':
        out += "\\u003e";
        break;
      case '&':
        out += "\\u0026";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string RenderReportHtml(const nlohmann::json& report, const ReportAssets& assets) {
  if (!report.is_object()) throw InputError("report.html: the report is not a JSON object");
  if (!assets.top_view.bytes.empty()) CheckMime(assets.top_view);
  for (const ReportImage& frame : assets.frames) CheckMime(frame);

  std::string h;
  h.reserve(2'000'000 + assets.viewer_glb.size() * 4 / 3 + assets.top_view.bytes.size() * 4 / 3);
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       "<meta name=\"generator\" content=\"jointdq\">\n<title>";
  const json* joint = Get(report, "joint");
  h += joint && Get(*joint, "id") ? "Joint " + Field(*joint, "id") + " &mdash; " : "";
  h += "jointdq inspection report</title>\n<style>\n";
  h += embedded::ReportCss();
  h += "</style>\n</head>\n<body data-viewer=\"";
  h += assets.viewer_glb.empty() ? "none" : "pending";
  h += "\" data-charts=\"pending\">\n";

  AppendHeader(h, report);
  AppendWarnings(h, report);
  AppendTopView(h, assets);
  AppendSweep(h, report);
  AppendSpalls(h, report);
  AppendViewer(h, report, assets);
  AppendFrames(h, assets);
  AppendProcessing(h, report);

  h += "<footer>Generated by jointdq";
  if (Get(report, "jointdq_version")) h += " " + Field(report, "jointdq_version");
  h += ". This file is self-contained: it opens offline, and the report's JSON is embedded in "
       "it (script#report-data).</footer>\n";

  h += "<script type=\"application/json\" id=\"report-data\">";
  h += JsonForScriptBlock(report);
  h += "</script>\n<script>\n";
  h += ScriptText(embedded::ChartJs());
  h += "\n</script>\n<script>\n";
  h += ScriptText(embedded::ViewerJs());
  h += "\n</script>\n<script>\n";
  h += ScriptText(embedded::ReportJs());
  h += "\n</script>\n</body>\n</html>\n";
  return h;
}

void WriteReportHtml(const std::filesystem::path& path, const nlohmann::json& report,
                     const ReportAssets& assets) {
  WriteTextFileAtomically(path, RenderReportHtml(report, assets));
}

}  // namespace jointdq::report

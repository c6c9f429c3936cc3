// report.html: the inspection report as one self-contained HTML file that opens offline from
// file:// in any browser: verdict, top view, masked frames, threshold sweep plot (Chart.js),
// per-spall table, interactive 3D view of the mesh (three.js), processing details, warnings.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace jointdq::report {

// An image embedded in the report.
struct ReportImage {
  std::string caption;
  std::string mime;   // "image/png", "image/jpeg" or "image/webp"
  std::string bytes;  // the encoded file; empty = no image
};

struct ReportAssets {
  std::string viewer_glb;           // GLB bytes for the 3D view (MeshToGlb); empty = no 3D view
  ReportImage top_view;             // RenderTopView as PNG; empty bytes = none
  std::vector<ReportImage> frames;  // sample colour-masked frames
};

// The HTML of the report for `report` (report.json, schema "jointdq.report" version 1; every
// field is optional, unknown fields are ignored). All text from the JSON is HTML-escaped and the
// JSON itself is embedded in <script type="application/json" id="report-data">.
//
// Completion markers, for tests and readers: <body data-viewer> becomes "ok" once the 3D view
// drew the mesh ("error: ..." on failure, "none" without a mesh); each chart's <figure
// data-chart> becomes "ok" ("empty" without data, "error: ..."), and <body data-charts> "ok"
// when every chart is done without error.
// Throws InputError if `report` is not a JSON object or an image has an unsupported MIME type.
[[nodiscard]] std::string RenderReportHtml(const nlohmann::json& report,
                                           const ReportAssets& assets);

// RenderReportHtml written atomically to `path`.
void WriteReportHtml(const std::filesystem::path& path, const nlohmann::json& report,
                     const ReportAssets& assets);

// Text made safe for HTML element content and quoted attribute values (& < > " ').
[[nodiscard]] std::string EscapeHtml(std::string_view text);

// `report` serialised for a <script type="application/json"> block: '<', '>' and '&' become
// \u003c, \u003e, \u0026, so no "</script>" or "<!--" can end or alter the block; invalid
// UTF-8 is replaced. JSON.parse of the result gives back `report`.
[[nodiscard]] std::string JsonForScriptBlock(const nlohmann::json& report);

}  // namespace jointdq::report

#include "report/report_html.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "report/embedded_web.h"

namespace jointdq::report {
namespace {

using nlohmann::json;

json SampleReport() {
  return json::parse(R"({"schema":"jointdq.report","schema_version":1,"jointdq_version":"0.2.0",
    "created":"2026-12-13T11:00:00Z","joint":{"id":"J-17","site":"Main St","date":"2026-12-13"},
    "input":"/path/video.mp4","decided_by":"red","jdi_percent":1.23,"damage_area_mm2":460.1,
    "acceptable":true,"accept_below_percent":3.0,"threshold":230,"rule":"red","length_mm":500,
    "dmax_mm":25,"scale_source":"markers","scale_uncertainty_percent":0.2,
    "jdi":{"red":{"jdi_percent":1.23,"damage_area_mm2":460.1,"acceptable":true},
           "probability":{"jdi_percent":1.3,"damage_area_mm2":480.0,"acceptable":true,
                          "min_probability":0.5}},
    "sweep":[{"threshold":100,"jdi_percent":2.0,"damage_area_mm2":700.0},
             {"threshold":230,"jdi_percent":1.23,"damage_area_mm2":460.1}],
    "spalls":[{"id":1,"side":"left","x_from_mm":10.0,"x_to_mm":60.0,"length_mm":50.0,
               "width_mm":18.0,"max_depth_mm":6.5,"area_mm2":300.0,"volume_mm3":900.0,
               "severity":"low"}],
    "severity_rule":{"low":"width < 25 mm","medium":"25-75 mm","high":"> 75 mm","source":"ASTM"},
    "frames_used":50,"frames_registered":48,
    "camera_height_mm":{"median":412.4,"min":371.0,"max":455.6},
    "timings_s":{"segment":10.1,"reconstruct":55.0,"quantify":0.5,"report":2.0,"total":68.0},
    "mesh":{"vertices":300000,"faces":600000,"surface_area_mm2":100000.0},
    "files":{"mesh_glb":"mesh.glb","top_view":"top_view.png"},
    "warnings":["few markers"]})");
}

// The text of the <script type="application/json" id="report-data"> block.
std::string EmbeddedJson(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"report-data\">";
  const size_t begin = html.find(open);
  if (begin == std::string::npos) return {};
  const size_t end = html.find("</script>", begin);
  return html.substr(begin + open.size(), end - begin - open.size());
}

TEST(ReportHtml, HasEverySection) {
  ReportAssets assets;
  assets.viewer_glb = "glTF-bytes";
  assets.top_view = {"top", "image/png", "\x89PNG"};
  assets.frames.push_back({"frame 12", "image/jpeg", "\xff\xd8"});
  const std::string html = RenderReportHtml(SampleReport(), assets);
  for (const char* needle : {"<!DOCTYPE html>",
                             "ACCEPTABLE",
                             "1.23",
                             "460.1",
                             "J-17",
                             "Main St",
                             "2026-12-13",
                             "markers",
                             "id=\"top-view\"",
                             "data:image/png;base64,",
                             "data:image/jpeg;base64,",
                             "frame 12",
                             "id=\"sweep-chart\"",
                             "id=\"spall-table\"",
                             "id=\"mesh-glb\"",
                             "id=\"viewer\"",
                             "id=\"timings-chart\"",
                             "few markers",
                             "ASTM",
                             "Frames registered",
                             "412&nbsp;mm (371&ndash;456)",
                             "data-viewer=\"pending\"",
                             "JointdqViewer",
                             "Chart.js"}) {
    EXPECT_NE(html.find(needle), std::string::npos) << needle;
  }
  EXPECT_EQ(html.find("NOT ACCEPTABLE"), std::string::npos);
  // Stages in pipeline order, the total last.
  EXPECT_LT(html.find("<th>segment"), html.find("<th>reconstruct"));
  EXPECT_LT(html.find("<th>reconstruct"), html.find("<th>quantify"));
  EXPECT_LT(html.find("<th>report"), html.find("<th>total"));
  // No network: no http(s) resource is loaded.
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
}

TEST(ReportHtml, VerdictNotAcceptable) {
  json report = SampleReport();
  report["acceptable"] = false;
  report["jdi_percent"] = 4.5;
  const std::string html = RenderReportHtml(report, {});
  EXPECT_NE(html.find("NOT ACCEPTABLE"), std::string::npos);
  EXPECT_NE(html.find("verdict bad"), std::string::npos);
  EXPECT_NE(html.find("data-viewer=\"none\""), std::string::npos);
}

TEST(ReportHtml, StatesTheMeasuredStretch) {
  json report = SampleReport();
  EXPECT_EQ(RenderReportHtml(report, {}).find("Measured stretch"), std::string::npos);
  report["window"] = {{"source", "markers"},
                      {"x_from_mm", -240.0},
                      {"x_to_mm", 260.0},
                      {"faces_outside", 900},
                      {"area_outside_mm2", 51234.4}};
  std::string html = RenderReportHtml(report, {});
  EXPECT_NE(html.find("<th>Measured stretch</th><td>x -240&nbsp;mm to 260&nbsp;mm, placed by "
                      "markers; 51234&nbsp;mm&sup2; of surface beyond it not counted</td>"),
            std::string::npos);
  report["window"] = {{"source", "whole mesh"}, {"x_from_mm", nullptr}, {"x_to_mm", nullptr}};
  html = RenderReportHtml(report, {});
  EXPECT_NE(html.find("<th>Measured stretch</th><td>the whole mesh</td>"), std::string::npos);
}

TEST(ReportHtml, ShowsTheAreaSeenFromAboveOnThePlan) {
  json report = SampleReport();
  report["damage_planimetric_area_mm2"] = 300.0;
  EXPECT_NE(RenderReportHtml(report, {})
                .find("<th>Damaged area seen from above</th><td>300.0&nbsp;mm&sup2;</td>"),
            std::string::npos);
  report["jdi"]["faces_decided_by"] = "vertices";
  report["jdi"]["plan"] = {{"jdi_percent", 1.4},
                           {"damage_area_mm2", 520.0},
                           {"damage_planimetric_area_mm2", 321.5},
                           {"acceptable", true}};
  report["jdi"]["vertices"] = report["jdi"]["red"];
  const std::string html = RenderReportHtml(report, {});
  EXPECT_NE(html.find("<th>Damaged area seen from above</th><td>321.5&nbsp;mm&sup2; on the "
                      "views' plan (the JDI's faces: 300.0&nbsp;mm&sup2;)</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<th>Faces decided by</th><td>their three vertices' colours (the "
                      "paper)</td>"),
            std::string::npos);
  // The JDI table lists the plan's JDI, and no row for the string beside them.
  EXPECT_NE(html.find("<tr><td>plan</td><td class=\"num\">1.40&nbsp;%</td>"), std::string::npos);
  EXPECT_EQ(html.find("<tr><td>faces_decided_by</td>"), std::string::npos);
}

TEST(ReportHtml, MinimalReportRenders) {
  for (const json& report :
       {json::object(), json{{"sweep", json::array()}, {"spalls", json::array()}},
        json{{"joint", nullptr}, {"jdi", 3}, {"timings_s", "x"}, {"warnings", json::array()}}}) {
    const std::string html = RenderReportHtml(report, {});
    EXPECT_NE(html.find("NO VERDICT"), std::string::npos);
    EXPECT_NE(html.find("No damaged regions."), std::string::npos);
    EXPECT_EQ(json::parse(EmbeddedJson(html)), report);
  }
  EXPECT_THROW((void)RenderReportHtml(json::array(), {}), InputError);
}

TEST(ReportHtml, EscapesTextFromTheJson) {
  json report = SampleReport();
  const std::string evil = "<script>alert('x')</script><img src=x onerror=alert(1)>&amp;";
  report["joint"]["id"] = evil;
  report["joint"]["site"] = "\"><b>";
  report["warnings"] = {evil};
  report["spalls"][0]["severity"] = evil;
  report["jdi"]["<i>"] = {{"jdi_percent", 1.0}};
  report["files"]["x"] = "javascript:alert(1)";
  report["input"] = "</script><!--";
  ReportAssets assets;
  assets.frames.push_back({evil, "image/png", "x"});
  const std::string html = RenderReportHtml(report, assets);
  // The page before the scripts: everything that shows text from the JSON.
  const std::string page = html.substr(0, html.find("<script type=\"application/json\""));
  EXPECT_EQ(page.find("<script>alert"), std::string::npos);
  EXPECT_EQ(page.find("<img src=x"), std::string::npos);
  EXPECT_EQ(page.find("<b>"), std::string::npos);
  EXPECT_EQ(page.find("<i>"), std::string::npos);
  EXPECT_EQ(page.find("</script><!--"), std::string::npos);
  EXPECT_EQ(page.find("href=\"javascript:"), std::string::npos);
  EXPECT_NE(page.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(page.find("&amp;amp;"), std::string::npos);
  // The JSON block cannot be closed early, and parses back to the report.
  const std::string embedded = EmbeddedJson(html);
  EXPECT_EQ(embedded.find('<'), std::string::npos);
  EXPECT_EQ(json::parse(embedded), report);
}

TEST(ReportHtml, InvalidUtf8IsReplacedNotFatal) {
  json report = SampleReport();
  report["joint"]["site"] = std::string(
      "Stra\xdf"
      "e");  // Latin-1, not UTF-8
  const std::string html = RenderReportHtml(report, {});
  EXPECT_TRUE(json::parse(EmbeddedJson(html)).is_object());
}

TEST(ReportHtml, RejectsUnknownImageTypes) {
  ReportAssets assets;
  assets.top_view = {"top", "text/html", "<b>"};
  EXPECT_THROW((void)RenderReportHtml(SampleReport(), assets), InputError);
}

TEST(ReportHtml, EmbeddedScriptsCannotBreakTheirBlocks) {
  for (std::string_view js : {embedded::ViewerJs(), embedded::ChartJs(), embedded::ReportJs()}) {
    EXPECT_GT(js.size(), 100u);
    EXPECT_EQ(js.find("<!--"), std::string_view::npos);
    EXPECT_EQ(js.find("</script"), std::string_view::npos);
  }
  EXPECT_NE(embedded::ViewerJs().find("JointdqViewer"), std::string_view::npos);
  EXPECT_NE(embedded::ChartJs().find("Chart.js v4"), std::string_view::npos);
  EXPECT_FALSE(embedded::ReportCss().empty());
}

TEST(EscapeHtml, EscapesTheFiveCharacters) {
  EXPECT_EQ(EscapeHtml("a&b<c>d\"e'f"), "a&amp;b&lt;c&gt;d&quot;e&#39;f");
  EXPECT_EQ(EscapeHtml("plain é"), "plain é");
}

}  // namespace
}  // namespace jointdq::report

// Opens generated report.html files in headless Chromium (software WebGL via SwiftShader) and
// checks the completion markers the page sets: the 3D view drew the mesh, the charts rendered.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "report/glb.h"
#include "report/report_html.h"
#include "report/top_view.h"
#include "testing/analytic_meshes.h"
#include "testing/run_command.h"

namespace jointdq::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::kDamageRed;
using testing::RunCommand;

// Flags that give headless Chromium a working WebGL context without a GPU, as root in a
// container: SwiftShader through ANGLE (--enable-unsafe-swiftshader is needed since Chromium
// 139 for the software fallback), no sandbox, /tmp instead of a small /dev/shm.
constexpr const char* kChromiumFlags =
    "--headless=new --no-sandbox --disable-gpu --use-angle=swiftshader "
    "--enable-unsafe-swiftshader --disable-dev-shm-usage --no-first-run "
    "--no-default-browser-check --disable-extensions --virtual-time-budget=15000";

bool HaveChromium() { return RunCommand("command -v chromium").exit_code == 0; }

json Report() {
  return {{"schema", "jointdq.report"},
          {"schema_version", 1},
          {"joint", {{"id", "J-test"}}},
          {"decided_by", "red"},
          {"jdi_percent", 1.5},
          {"damage_area_mm2", 562.5},
          {"acceptable", true},
          {"accept_below_percent", 3.0},
          {"threshold", 230},
          {"rule", "red"},
          {"sweep",
           {{{"threshold", 150}, {"jdi_percent", 2.5}, {"damage_area_mm2", 900.0}},
            {{"threshold", 190}, {"jdi_percent", 1.9}, {"damage_area_mm2", 700.0}},
            {{"threshold", 230}, {"jdi_percent", 1.5}, {"damage_area_mm2", 562.5}}}},
          {"spalls", json::array()},
          {"frames_used", 3},
          {"frames_registered", 3},
          {"timings_s", {{"segment", 1.0}, {"reconstruct", 2.0}, {"total", 3.0}}}};
}

// The DOM Chromium dumps after loading `html` from a file:// URL.
std::string DumpDom(const std::string& name, const std::string& html) {
  const fs::path dir = fs::temp_directory_path() / ("jointdq_browser_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path page = dir / "report.html";
  std::ofstream(page, std::ios::binary) << html;
  const fs::path dom = dir / "dom.html";
  const std::string command = "(timeout 60 chromium " + std::string(kChromiumFlags) +
                              " --user-data-dir='" + (dir / "profile").string() +
                              "' --dump-dom 'file://" + page.string() + "' > '" + dom.string() +
                              "' 2> '" + (dir / "chromium.log").string() + "')";
  const auto result = RunCommand(command);
  EXPECT_EQ(result.exit_code, 0) << result.output;
  std::ifstream in(dom, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  fs::remove_all(dir);
  return text;
}

// The value of attribute `name` on the dumped <body> (the first "<body" is the element; the
// embedded scripts come after it).
std::string BodyAttribute(const std::string& dom, const std::string& name) {
  const size_t body = dom.find("<body");
  const size_t end = dom.find('>', body);
  if (body == std::string::npos || end == std::string::npos) return "(no body)";
  const std::string tag = dom.substr(body, end - body);
  const std::string key = " " + name + "=\"";
  const size_t at = tag.find(key);
  if (at == std::string::npos) return "(missing)";
  const size_t value = at + key.size();
  return tag.substr(value, tag.find('"', value) - value);
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

ReportAssets Assets() {
  const ColoredMesh mesh = testing::MakeGrid(60, 20, 5.0, {0.0, -50.0},
                                             testing::Rectangle(100, 150, -10, 20, kDamageRed));
  ReportAssets assets;
  assets.viewer_glb = MeshToGlb(mesh);
  assets.top_view = {"top view", "image/png", EncodePng(RenderTopView(mesh, {}, 1.0))};
  return assets;
}

TEST(ReportBrowser, ViewerAndChartsRender) {
  if (!HaveChromium()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh)";
  const std::string dom = DumpDom("ok", RenderReportHtml(Report(), Assets()));
  EXPECT_EQ(BodyAttribute(dom, "data-viewer"), "ok");
  EXPECT_EQ(BodyAttribute(dom, "data-charts"), "ok");
  EXPECT_EQ(Count(dom, "data-chart=\"ok\""), 2);  // the sweep and the timings
  EXPECT_NE(dom.find("<canvas"), std::string::npos);
}

TEST(ReportBrowser, CorruptedMeshReportsAnError) {
  if (!HaveChromium()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh)";
  ReportAssets assets = Assets();
  assets.viewer_glb = "glTF" + std::string(64, '\x01');  // a GLB header with garbage
  json report = Report();
  report["sweep"] = json::array();
  const std::string dom = DumpDom("corrupt", RenderReportHtml(report, assets));
  EXPECT_EQ(BodyAttribute(dom, "data-viewer").rfind("error", 0), 0u)
      << BodyAttribute(dom, "data-viewer");
  EXPECT_EQ(Count(dom, "data-chart=\"empty\""), 1);  // no sweep
  EXPECT_EQ(Count(dom, "data-chart=\"ok\""), 1);
}

// Joint ids, sites and dates are whatever the user typed: HTML, script, quotes, newlines, a
// path, an HTML comment that would change how the page's own scripts are parsed, 10 kB of
// text. The page shows them as text, no script of theirs runs, and the page's own scripts
// still do.
TEST(ReportBrowser, HostileStringsShowAsText) {
  if (!HaveChromium()) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh)";
  json report = Report();
  const std::string id =
      "<script>document.body.setAttribute('data-pwned','id')</script>\"'../../etc/passwd";
  const std::string site =
      "\"><img src=x onerror=\"document.body.setAttribute('data-pwned','site')\">\nline 2";
  const std::string date = "<!--<script>2026-01-01</title><svg onload=alert(1)>";
  report["joint"] = {{"id", id}, {"site", site}, {"date", date}};
  report["warnings"] = {
      "</script><script>document.body.setAttribute('data-pwned','warning')"
      "</script>" +
      std::string(10000, 'x')};
  const std::string dom = DumpDom("hostile", RenderReportHtml(report, Assets()));
  EXPECT_EQ(BodyAttribute(dom, "data-pwned"), "(missing)");
  EXPECT_EQ(dom.find("<img src=\"x\""), std::string::npos);
  EXPECT_EQ(dom.find("<svg"), std::string::npos);
  // Shown as text (Chromium writes text nodes back escaped).
  EXPECT_NE(dom.find("&lt;script&gt;document.body.setAttribute('data-pwned','id')"),
            std::string::npos);
  EXPECT_NE(dom.find("&lt;!--&lt;script&gt;2026-01-01"), std::string::npos);
  EXPECT_NE(dom.find(std::string(10000, 'x')), std::string::npos);
  // The page's own scripts ran to the end.
  EXPECT_EQ(BodyAttribute(dom, "data-viewer"), "ok");
  EXPECT_EQ(BodyAttribute(dom, "data-charts"), "ok");
}

}  // namespace
}  // namespace jointdq::report

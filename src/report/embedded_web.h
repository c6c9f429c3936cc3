// The web files embedded in report.html, compiled into the library by CMake from web/ (see
// src/report/CMakeLists.txt and docs/report.md).
#pragma once

#include <string_view>

namespace jointdq::embedded {

// The 3D viewer: web/viewer.js with three.js, GLTFLoader and OrbitControls, bundled by esbuild
// into one classic script that defines the global `JointdqViewer`.
[[nodiscard]] std::string_view ViewerJs();

// Chart.js's UMD build (chart.js/dist/chart.umd.js), which defines the global `Chart`.
[[nodiscard]] std::string_view ChartJs();

// web/report.js: the page script (charts from the embedded JSON, starting the 3D view).
[[nodiscard]] std::string_view ReportJs();

// web/report.css: the page's style sheet.
[[nodiscard]] std::string_view ReportCss();

}  // namespace jointdq::embedded

# The inspection report: report.html (self-contained, with three.js and Chart.js embedded), the
# GLB export and the top view.

# The web libraries come from npm (web/package.json, web/package-lock.json): `npm ci` in web/,
# which scripts/setup.sh and scripts/test.sh run. The viewer bundle is built here by esbuild.
set(JOINTDQ_WEB_DIR ${PROJECT_SOURCE_DIR}/web)
set(_esbuild ${JOINTDQ_WEB_DIR}/node_modules/.bin/esbuild)
set(_chart_js ${JOINTDQ_WEB_DIR}/node_modules/chart.js/dist/chart.umd.js)
foreach(_needed ${_esbuild} ${_chart_js} ${JOINTDQ_WEB_DIR}/node_modules/three/package.json)
  if(NOT EXISTS ${_needed})
    message(FATAL_ERROR
      "jointdq report: ${_needed} is missing: the report's web libraries (three.js, Chart.js, "
      "esbuild) are not installed. Run scripts/setup.sh, or `npm ci` in ${JOINTDQ_WEB_DIR}.")
  endif()
endforeach()

set(_viewer_bundle ${CMAKE_CURRENT_BINARY_DIR}/viewer.bundle.js)
add_custom_command(
  OUTPUT ${_viewer_bundle}
  COMMAND ${_esbuild} viewer.js --bundle --minify --format=iife --target=es2020
          --log-level=warning --outfile=${_viewer_bundle}
  WORKING_DIRECTORY ${JOINTDQ_WEB_DIR}
  DEPENDS ${JOINTDQ_WEB_DIR}/viewer.js ${JOINTDQ_WEB_DIR}/package-lock.json
  COMMENT "Bundling the report's 3D viewer (three.js) with esbuild"
  VERBATIM)

# Each web file becomes a generated C++ source defining std::string_view embedded::NAME().
set(_embedded_sources)
foreach(_pair "ViewerJs|${_viewer_bundle}" "ChartJs|${_chart_js}"
              "ReportJs|${JOINTDQ_WEB_DIR}/report.js" "ReportCss|${JOINTDQ_WEB_DIR}/report.css")
  string(REPLACE "|" ";" _pair "${_pair}")
  list(GET _pair 0 _name)
  list(GET _pair 1 _input)
  set(_output ${CMAKE_CURRENT_BINARY_DIR}/embedded_${_name}.cc)
  add_custom_command(
    OUTPUT ${_output}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${_input} -DOUTPUT=${_output} -DNAME=${_name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
    DEPENDS ${_input} ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
    COMMENT "Embedding ${_name} for report.html"
    VERBATIM)
  list(APPEND _embedded_sources ${_output})
endforeach()

find_package(TinyGLTF REQUIRED)

add_library(jointdq_report
  base64.cc
  glb.cc
  report_html.cc
  top_view.cc
  ${_embedded_sources}
)
target_link_libraries(jointdq_report
  PUBLIC jointdq_io jointdq_core nlohmann_json::nlohmann_json opencv_core
  PRIVATE TinyGLTF::TinyGLTF opencv_imgproc opencv_imgcodecs)

jointdq_add_test(report_test
  SOURCES base64_test.cc glb_test.cc top_view_test.cc report_html_test.cc
  LIBS jointdq_report jointdq_testing TinyGLTF::TinyGLTF opencv_imgcodecs)

# Opens a generated report.html in headless Chromium and checks that the 3D view and the
# charts rendered.
jointdq_add_test(report_browser_test SLOW "*"
  SOURCES report_browser_test.cc
  LIBS jointdq_report jointdq_testing opencv_imgcodecs)

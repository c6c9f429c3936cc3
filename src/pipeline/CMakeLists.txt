# jointdq run: the whole inspection (frames -> segment -> reconstruct -> quantify -> report ->
# history), batch manifests.

# What the pipeline reads from files besides its inputs - batch manifests and the stage record
# (stages.json) - and the JDI mode names: no libtorch, so they build without the segmentation
# stage too and the fuzzers (fuzz/) reach them.
add_library(jointdq_pipeline_files jdi_mode.cc manifest.cc stage_runner.cc)
target_link_libraries(jointdq_pipeline_files
  PUBLIC jointdq_quantify nlohmann_json::nlohmann_json
  PRIVATE jointdq_core jointdq_reconstruct fmt::fmt)

if(NOT JOINTDQ_SEGMENT)
  return()
endif()

add_library(jointdq_pipeline
  inspect.cc
  joint_window.cc
  report_json.cc
)
target_link_libraries(jointdq_pipeline
  PUBLIC jointdq_pipeline_files jointdq_quantify nlohmann_json::nlohmann_json
  PRIVATE jointdq_segment jointdq_reconstruct jointdq_report jointdq_history fmt::fmt
          spdlog::spdlog opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(jointdq_pipeline PRIVATE JOINTDQ_VERSION="${PROJECT_VERSION}")

jointdq_add_test(pipeline_test SOURCES joint_window_test.cc manifest_test.cc report_warnings_test.cc
  stage_runner_test.cc
  LIBS jointdq_pipeline jointdq_reconstruct)

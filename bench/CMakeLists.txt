find_package(benchmark REQUIRED)

# Quantify on a 2-million-face binary PLY: parse, DQA, and both together.
add_executable(quantify_bench quantify_bench.cc)
target_link_libraries(quantify_bench PRIVATE jointdq_quantify jointdq_testing benchmark::benchmark)

# jointdq synth: render speed of one 1920x1080 frame, and a checker of an output folder.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs aruco)
add_executable(synth_bench synth_bench.cc)
target_link_libraries(synth_bench PRIVATE jointdq_synth benchmark::benchmark)
add_executable(synth_eval synth_eval.cc)
target_link_libraries(synth_eval PRIVATE jointdq_synth opencv_core opencv_imgcodecs opencv_aruco)
add_executable(synth_contact_sheet synth_contact_sheet.cc)
target_link_libraries(synth_contact_sheet PRIVATE jointdq_synth opencv_core opencv_imgproc opencv_imgcodecs)

if(JOINTDQ_SEGMENT)
  # Segmentation inference speed at 1920x1080 on 2 threads.
  add_executable(segment_bench segment_bench.cc)
  target_link_libraries(segment_bench PRIVATE jointdq_segment benchmark::benchmark opencv_imgcodecs)

  # Held-out 2D evaluation of a model on new synthetic joints (the README's segmentation table).
  add_executable(segment_eval segment_eval.cc)
  target_link_libraries(segment_eval PRIVATE jointdq_segment jointdq_synth opencv_imgcodecs)

  # How much of the true damage the camera can see, and the model's recall on each kind.
  add_executable(visibility_eval visibility_eval.cc)
  target_link_libraries(visibility_eval PRIVATE jointdq_segment jointdq_synth opencv_imgproc opencv_imgcodecs)
endif()

# jointdq reconstruct against synth ground truth and on real photographs (docs/reconstruct.md).
add_executable(reconstruct_eval reconstruct_eval.cc)
target_link_libraries(reconstruct_eval PRIVATE jointdq_reconstruct jointdq_metrics jointdq_quantify nlohmann_json::nlohmann_json opencv_imgcodecs)

# The paper's Tables 2 and 3 for `jointdq run` on synthetic joints (bench/validate.sh).
add_executable(validate_eval validate_eval.cc)
target_link_libraries(validate_eval PRIVATE jointdq_reconstruct jointdq_quantify jointdq_metrics nlohmann_json::nlohmann_json fmt::fmt opencv_imgcodecs)

# Concurrent writer processes on the joint history, SQLite and PostgreSQL (bench/history_writers.sh).
add_executable(history_writers history_writers.cc)
target_link_libraries(history_writers PRIVATE jointdq_history jointdq_testing SQLite::SQLite3 CLI11::CLI11 fmt::fmt)

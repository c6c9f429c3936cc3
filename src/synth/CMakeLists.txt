find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs aruco)
find_package(OpenMP REQUIRED)

add_library(jointdq_synth
  annotations.cc
  camera.cc
  camera_effects.cc
  features.cc
  ground_truth.cc
  heightfield.cc
  lighting.cc
  markers.cc
  mask_eval.cc
  noise.cc
  renderer.cc
  scene.cc
  scene_random.cc
  sweep_record.cc
  synth.cc
  textures.cc
  video.cc
)
target_link_libraries(jointdq_synth
  PUBLIC jointdq_io nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_aruco OpenMP::OpenMP_CXX
          spdlog::spdlog fmt::fmt)

jointdq_add_test(synth_test
  SOURCES synth_test.cc
  LIBS jointdq_synth jointdq_quantify opencv_core opencv_imgcodecs opencv_aruco)

# End-to-end: the jointdq binary (defined in src/app) on bad and good input.
jointdq_add_test(synth_cli_test SOURCES synth_cli_test.cc LIBS jointdq_testing)
if(JOINTDQ_BUILD_TESTS)
  target_compile_definitions(synth_cli_test PRIVATE JOINTDQ_EXE="$<TARGET_FILE:jointdq>")
  add_dependencies(synth_cli_test jointdq)
endif()

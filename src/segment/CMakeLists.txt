# Stage 1-2 of the method: the deep-learning damage segmenter (libtorch) and its tools.

# The model file's description (architecture, input convention, provenance): plain JSON, built
# without libtorch too, so the fuzzers (fuzz/) reach its parser.
add_library(jointdq_model_info model_info.cc)
target_link_libraries(jointdq_model_info PUBLIC jointdq_core nlohmann_json::nlohmann_json)
jointdq_add_test(model_info_test SOURCES model_info_test.cc LIBS jointdq_model_info)

if(NOT JOINTDQ_SEGMENT)
  return()
endif()

add_library(jointdq_segment
  augment.cc
  dataset.cc
  evaluate.cc
  images.cc
  loss.cc
  model_file.cc
  mobilenet.cc
  mobilenet_v3.cc
  network.cc
  predictor.cc
  pretrained.cc
  segment_images.cc
  train.cc
)
target_link_libraries(jointdq_segment
  PUBLIC jointdq_io jointdq_metrics jointdq_model_info ${TORCH_LIBRARIES} opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_plot)
target_compile_definitions(jointdq_segment PRIVATE
  JOINTDQ_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

jointdq_add_test(segment_test SLOW "Train.LearnsCheckpointsAndResumes"
  SOURCES network_test.cc images_test.cc augment_test.cc loss_test.cc train_test.cc evaluate_test.cc
    predictor_test.cc pretrained_test.cc
  LIBS jointdq_segment opencv_imgproc opencv_imgcodecs)

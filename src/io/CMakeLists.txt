add_library(jointdq_io
  annotation_mask.cc
  annotations.cc
  colored_mesh.cc
  image_files.cc
  image_header.cc
  mesh_io.cc
  obj_reader.cc
  pixel_turn.cc
  ply_reader.cc
  ply_writer.cc
  tfjs_model.cc
)
target_link_libraries(jointdq_io
  PUBLIC jointdq_core nlohmann_json::nlohmann_json opencv_core
  PRIVATE tinyobjloader::tinyobjloader opencv_imgcodecs spdlog::spdlog fmt::fmt)

jointdq_add_test(io_test
  SOURCES annotation_mask_test.cc annotations_test.cc image_header_test.cc ply_reader_test.cc ply_writer_test.cc obj_reader_test.cc pixel_turn_test.cc mesh_io_test.cc tfjs_model_test.cc
  LIBS jointdq_io opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)

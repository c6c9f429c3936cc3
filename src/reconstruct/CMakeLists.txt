find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio features2d flann calib3d aruco)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)

# Stage 3: frames -> structure from motion -> metric scale -> slab alignment.
add_library(jointdq_reconstruct
  alignment.cc
  bundle_adjustment.cc
  camera_model.cc
  colmap_sfm.cc
  features.cc
  frames.cc
  geometry.cc
  markers.cc
  marker_sizes.cc
  orientation.cc
  dense.cc
  exif.cc
  height_map.cc
  joint_line.cc
  plane_sweep.cc
  reconstruct.cc
  reconstruct_files.cc
  sfm.cc
  view_fusion.cc
  plan_fusion.cc
)
target_link_libraries(jointdq_reconstruct
  PUBLIC jointdq_io Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio opencv_features2d opencv_flann
          opencv_calib3d opencv_aruco PkgConfig::EXIV2 Ceres::ceres nlohmann_json::nlohmann_json spdlog::spdlog
          fmt::fmt)

jointdq_add_test(reconstruct_test SLOW "Reconstruct.*"
  SOURCES colmap_sfm_test.cc exif_test.cc frames_test.cc geometry_test.cc joint_line_test.cc orientation_test.cc sfm_test.cc
          plan_fusion_test.cc reconstruct_files_test.cc
          reconstruct_test.cc
  LIBS jointdq_reconstruct jointdq_synth jointdq_metrics jointdq_quantify jointdq_testing opencv_core opencv_imgproc
       opencv_imgcodecs PkgConfig::EXIV2 nlohmann_json::nlohmann_json fmt::fmt)

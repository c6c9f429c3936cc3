add_library(jointdq_metrics mask_metrics.cc surface_distance.cc)
target_link_libraries(jointdq_metrics PUBLIC jointdq_core jointdq_io Eigen3::Eigen)

jointdq_add_test(metrics_test SOURCES mask_metrics_test.cc surface_distance_test.cc
  LIBS jointdq_metrics)

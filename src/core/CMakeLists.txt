find_package(Threads REQUIRED)

add_library(jointdq_core
  allocator.cc
  atomic_file.cc
  camera.cc
  camera_json.cc
  bounded_json.cc
  error.cc
  file_digest.cc
  folder_lock.cc
  openmp_policy.cc
  parallel.cc
  progress.cc
  subprocess.cc
)
target_include_directories(jointdq_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(jointdq_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Threads::Threads)

jointdq_add_test(core_test
  SOURCES allocator_test.cc atomic_file_test.cc camera_test.cc bounded_json_test.cc error_test.cc file_digest_test.cc folder_lock_test.cc
          parallel_test.cc subprocess_test.cc
  LIBS jointdq_core)

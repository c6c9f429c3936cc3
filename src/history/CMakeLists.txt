# The joint history database (an SQLite file, or a shared PostgreSQL database) and its trend
# plot: after quantify and reconstruct, before the report and the pipeline that record into it.
add_library(jointdq_history
  history.cc
  history_location.cc
  sqlite_history.cc
  postgres_history.cc
  trend_plot.cc
)
target_link_libraries(jointdq_history
  PUBLIC jointdq_core
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json spdlog::spdlog
          opencv_core opencv_imgproc opencv_imgcodecs)

jointdq_add_test(history_test
  SOURCES history_test.cc history_location_test.cc trend_plot_test.cc
  LIBS jointdq_history SQLite::SQLite3 opencv_core opencv_imgcodecs)

# Against a throwaway PostgreSQL server (src/testing/postgres_server.h); skipped where the
# server programs are not installed.
jointdq_add_test(postgres_history_test SLOW "*"
  SOURCES postgres_history_test.cc
  LIBS jointdq_history jointdq_testing SQLite::SQLite3 PostgreSQL::PostgreSQL nlohmann_json::nlohmann_json)
if(JOINTDQ_BUILD_TESTS)
  target_compile_definitions(postgres_history_test PRIVATE JOINTDQ_EXE="$<TARGET_FILE:jointdq>")
  add_dependencies(postgres_history_test jointdq)
endif()

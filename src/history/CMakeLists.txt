# The joint history database (SQLite) and its trend plot: after quantify and reconstruct, before
# the report and the pipeline that record into it.
add_library(jointdq_history
  history.cc
  trend_plot.cc
)
target_link_libraries(jointdq_history
  PUBLIC jointdq_core
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json opencv_core opencv_imgproc
          opencv_imgcodecs)

jointdq_add_test(history_test
  SOURCES history_test.cc trend_plot_test.cc
  LIBS jointdq_history SQLite::SQLite3 opencv_core opencv_imgcodecs)

# Batches of joints on a cluster: Slurm job arrays over `jointdq run --manifest` (docs/fleet.md).
# After the pipeline (each task is one `jointdq run`), before the command line.
add_library(jointdq_fleet slurm.cc)
target_link_libraries(jointdq_fleet
  PUBLIC jointdq_core
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt)

jointdq_add_test(fleet_test SOURCES slurm_test.cc LIBS jointdq_fleet)

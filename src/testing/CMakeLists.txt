# Analytic meshes with known answers, for tests, benchmarks and the shipped sample mesh; running
# commands; a throwaway PostgreSQL server for the history's PostgreSQL store.
add_library(jointdq_testing analytic_meshes.cc run_command.cc postgres_server.cc)
target_link_libraries(jointdq_testing PUBLIC jointdq_io)

# Regenerates data/sample/joint_sample.ply (a test checks the shipped file matches).
add_executable(jointdq_make_sample make_sample_mesh.cc)
target_link_libraries(jointdq_make_sample PRIVATE jointdq_testing)

jointdq_add_test(testing_test SOURCES analytic_meshes_test.cc LIBS jointdq_testing)

find_package(benchmark REQUIRED)

# Quantify on a 2-million-face binary PLY: parse, DQA, and both together.
add_executable(quantify_bench quantify_bench.cc)
target_link_libraries(quantify_bench PRIVATE jointdq_quantify jointdq_testing benchmark::benchmark)

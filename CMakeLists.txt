cmake_minimum_required(VERSION 3.25)
project(jointdq VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(JOINTDQ_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(JOINTDQ_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(JOINTDQ_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The segmentation stage links libtorch, which is not built with sanitizers; the sanitizer
# build in scripts/test.sh leaves it out.
option(JOINTDQ_SEGMENT "Build the libtorch segmentation stage (train, segment, evaluate-2d)" ON)
# libFuzzer harnesses (fuzz/, bench/fuzz.sh): clang only; every library is then instrumented for
# coverage and built with the sanitizers. Configure it with -DJOINTDQ_SEGMENT=OFF (libtorch is
# not instrumented; the segmenter's own file parser, the model description, is fuzzed anyway).
option(JOINTDQ_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang, with the sanitizers)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(JOINTDQ_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "JOINTDQ_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(JOINTDQ_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(JOINTDQ_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs plot)
if(JOINTDQ_SEGMENT)
  find_package(Torch REQUIRED)
endif()
find_package(tinyobjloader REQUIRED)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)  # libpq (libpq-dev), the history's shared store

if(JOINTDQ_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# jointdq_add_test(NAME [SLOW FILTER] SOURCES... LIBS ...): a GoogleTest executable beside the
# code it tests. Its tests carry the ctest label `fast` (unit tests: `scripts/test.sh --fast`),
# except those matching the GoogleTest filter FILTER (`*`: all of them), labelled `slow`:
# end-to-end runs, training, the browser. CI runs both; `ctest -j` starts the slow ones first
# (COST), so on a fresh clone, with no timings from an earlier run, the longest tests do not
# start last and run alone.
function(jointdq_add_test name)
  cmake_parse_arguments(ARG "" "SLOW" "SOURCES;LIBS" ${ARGN})
  if(NOT JOINTDQ_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  set(discover WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 120)
  set(environment ENVIRONMENT "JOINTDQ_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(NOT ARG_SLOW)
    gtest_discover_tests(${name} ${discover} PROPERTIES ${environment} LABELS fast)
    return()
  endif()
  gtest_discover_tests(${name} ${discover} TEST_FILTER "${ARG_SLOW}"
                       PROPERTIES ${environment} LABELS slow COST 100)
  if(NOT ARG_SLOW STREQUAL "*")
    gtest_discover_tests(${name} ${discover} TEST_FILTER "-${ARG_SLOW}"
                         PROPERTIES ${environment} LABELS fast)
  endif()
endfunction()

# Stages, lowest first: a folder never links a folder listed after it.
add_subdirectory(src/core)
add_subdirectory(src/io)
add_subdirectory(src/metrics)
add_subdirectory(src/quantify)
add_subdirectory(src/segment)  # without JOINTDQ_SEGMENT only the model file's description
add_subdirectory(src/synth)
add_subdirectory(src/reconstruct)
add_subdirectory(src/report)
add_subdirectory(src/history)
add_subdirectory(src/pipeline)  # without JOINTDQ_SEGMENT only its file readers
add_subdirectory(src/fleet)
add_subdirectory(src/testing)
add_subdirectory(src/app)

if(JOINTDQ_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(JOINTDQ_FUZZ)
  add_subdirectory(fuzz)
endif()

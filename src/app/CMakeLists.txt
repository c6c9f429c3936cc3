add_executable(jointdq
  main.cc
  quantify_command.cc
  synth_command.cc
  reconstruct_command.cc
  history_command.cc
)
target_compile_definitions(jointdq PRIVATE JOINTDQ_VERSION="${PROJECT_VERSION}")
if(JOINTDQ_SEGMENT)
  target_sources(jointdq PRIVATE train_command.cc import_weights_command.cc average_models_command.cc segment_command.cc evaluate_command.cc
                 run_command.cc run_output.cc slurm_run.cc demo_command.cc)
  target_link_libraries(jointdq PRIVATE jointdq_segment jointdq_pipeline jointdq_fleet)
  target_compile_definitions(jointdq PRIVATE JOINTDQ_HAVE_SEGMENT=1)
endif()
target_link_libraries(jointdq PRIVATE jointdq_quantify jointdq_synth jointdq_reconstruct jointdq_history CLI11::CLI11 spdlog::spdlog fmt::fmt)

# End-to-end tests: run the real binary on good and bad inputs.
jointdq_add_test(cli_test
  SLOW "CliTest.Train*:CliTest.FineTuning*:CliTest.ImportWeights*:CliTest.SegmentationBadInputs:CliTest.Reconstruct*"
  SOURCES cli_test.cc LIBS jointdq_testing jointdq_core)
if(JOINTDQ_BUILD_TESTS)
  target_compile_definitions(cli_test PRIVATE JOINTDQ_EXE="$<TARGET_FILE:jointdq>"
                             $<$<BOOL:${JOINTDQ_SEGMENT}>:JOINTDQ_HAVE_SEGMENT=1>)
  target_link_libraries(cli_test PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
  add_dependencies(cli_test jointdq)
endif()

# End-to-end tests of `jointdq history` on a database seeded through the library.
jointdq_add_test(history_cli_test SOURCES history_cli_test.cc LIBS jointdq_history jointdq_testing)
if(JOINTDQ_BUILD_TESTS)
  target_compile_definitions(history_cli_test PRIVATE JOINTDQ_EXE="$<TARGET_FILE:jointdq>")
  target_link_libraries(history_cli_test PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json opencv_core
                        opencv_imgcodecs)
  add_dependencies(history_cli_test jointdq)
endif()

if(JOINTDQ_SEGMENT)
  jointdq_add_test(run_cli_test SLOW "*" SOURCES run_cli_test.cc LIBS jointdq_testing)
  if(JOINTDQ_BUILD_TESTS)
    target_compile_definitions(run_cli_test PRIVATE JOINTDQ_EXE="$<TARGET_FILE:jointdq>")
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(EXIV2 REQUIRED IMPORTED_TARGET exiv2)
    target_link_libraries(run_cli_test PRIVATE nlohmann_json::nlohmann_json PkgConfig::EXIV2
                                               opencv_core opencv_imgcodecs opencv_imgproc)
    add_dependencies(run_cli_test jointdq)
  endif()
endif()

install(TARGETS jointdq RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/models/jointdq-damage.pt DESTINATION share/jointdq/models OPTIONAL)
install(FILES ${PROJECT_SOURCE_DIR}/models/pretrained/mobilenetv2-imagenet.pt
        DESTINATION share/jointdq/models/pretrained OPTIONAL)

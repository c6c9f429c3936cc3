# libFuzzer harnesses, one per input jointdq parses itself (docs/reliability.md). Built only with
# -DJOINTDQ_FUZZ=ON and clang, which instruments every library for coverage and builds them with
# AddressSanitizer + UndefinedBehaviorSanitizer; bench/fuzz.sh builds and runs them.
set(harnesses
  ply_fuzz          jointdq_io
  obj_fuzz          jointdq_io
  via_fuzz          jointdq_io
  coco_fuzz         jointdq_io
  scene_json_fuzz   jointdq_synth
  recon_files_fuzz  jointdq_reconstruct
  intrinsics_fuzz   jointdq_reconstruct
  manifest_fuzz     jointdq_pipeline_files
  model_info_fuzz   jointdq_model_info
  exif_fuzz         jointdq_reconstruct
  history_fuzz      jointdq_history
  stage_record_fuzz jointdq_pipeline_files
  tfjs_model_fuzz   jointdq_io
  image_header_fuzz jointdq_io
)
add_custom_target(fuzz)
list(LENGTH harnesses n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET harnesses ${i} name)
  list(GET harnesses ${j} lib)
  add_executable(${name} ${name}.cc quiet_logs.cc)
  target_link_libraries(${name} PRIVATE ${lib} spdlog::spdlog opencv_core opencv_imgcodecs)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz ${name})
endforeach()

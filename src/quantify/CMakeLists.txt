add_library(jointdq_quantify
  damage_rule.cc
  damage_regions.cc
  quantify.cc
  quantify_json.cc
  spalls.cc
)
target_link_libraries(jointdq_quantify
  PUBLIC jointdq_io nlohmann_json::nlohmann_json)

jointdq_add_test(quantify_test
  SOURCES damage_rule_test.cc quantify_test.cc damage_regions_test.cc quantify_json_test.cc spalls_test.cc
  LIBS jointdq_quantify jointdq_testing)

#include "core/bounded_json.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace jointdq {
namespace {

std::string Nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

TEST(BoundedJson, ParsesUpToTheDepthLimit) {
  const BoundedJson j = ParseBoundedJson(R"({"a": [1, {"b": null}], "c": "x"})");
  ASSERT_TRUE(j.ok()) << j.error;
  EXPECT_EQ(j.value["a"][1]["b"], nullptr);
  EXPECT_TRUE(ParseBoundedJson(Nested(kMaxJsonDepth)).ok());
  std::istringstream in(R"([1, 2, 3])");
  EXPECT_EQ(ParseBoundedJson(in).value.size(), 3u);
}

TEST(BoundedJson, RefusesDeepNestingWithoutRecursing) {
  // 10^5 levels: the value would overflow the stack when copied or destroyed; it is never built.
  for (const std::string& text :
       {Nested(kMaxJsonDepth + 1), Nested(100000), "{\"a\":" + Nested(100000) + "}"}) {
    const BoundedJson j = ParseBoundedJson(text);
    EXPECT_FALSE(j.ok());
    EXPECT_TRUE(j.value.is_discarded());
    EXPECT_NE(j.error.find("nested deeper than 64 levels"), std::string::npos) << j.error;
  }
}

TEST(BoundedJson, MalformedTextIsAnErrorNotAnException) {
  for (const char* text : {"", "{", "[1, 2", "{\"a\" 1}", "nul", "\"\\ud800\""}) {
    const BoundedJson j = ParseBoundedJson(text);
    EXPECT_FALSE(j.ok()) << text;
    EXPECT_NE(j.error.find("malformed JSON"), std::string::npos) << j.error;
  }
}

TEST(BoundedJson, IntegersAreCheckedNotConverted) {
  const nlohmann::json j = nlohmann::json::parse(
      R"({"w": 1920, "big": 1e74, "half": 2.5, "neg": -3, "huge": 18446744073709551615, "s": "7"})");
  EXPECT_EQ(JsonInteger(j.at("w")), 1920);
  EXPECT_EQ(JsonInteger(j, "missing", 4), 4);
  EXPECT_EQ(JsonInteger<long long>(j.at("neg")), -3);
  // Found by fuzz/model_info_fuzz: get<int>() on 1e74 is undefined behaviour.
  for (const char* key : {"big", "half", "huge", "s"}) {
    EXPECT_THROW((void)JsonInteger(j.at(key)), nlohmann::json::type_error) << key;
  }
  EXPECT_THROW((void)JsonInteger<std::uint32_t>(j.at("neg")), nlohmann::json::type_error);
  EXPECT_EQ(JsonStringOr(j, "s", "x"), "7");
  EXPECT_EQ(JsonStringOr(j, "w", "x"), "x");  // not a string
  EXPECT_EQ(JsonStringOr(nlohmann::json::array(), "s", "x"), "x");
}

}  // namespace
}  // namespace jointdq

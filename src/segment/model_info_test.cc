#include "segment/model_info.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"

namespace jointdq::segment {
namespace {

const char* kDescription =
    R"({"format": "jointdq.segmenter/1", "encoder": "mobilenetv2", "base_width": 32,
        "fpn_channels": 64, "head_stride": 2, "working_size": 1024,
        "probability_threshold": 0.6, "training": {}, "pretrained": null})";

std::string RefusalOf(const std::string& text) {
  try {
    (void)ModelInfoFromDescription(text, "model.pt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelInfo, ReadsADescriptionBackAsWritten) {
  const ModelInfo info = ModelInfoFromDescription(kDescription, "model.pt");
  EXPECT_EQ(info.network.encoder, "mobilenetv2");
  EXPECT_EQ(info.working_size, 1024);
  EXPECT_DOUBLE_EQ(info.probability_threshold, 0.6);
  EXPECT_TRUE(info.also_working_sizes.empty());
  EXPECT_FALSE(ToJson(info).contains("also_working_sizes"));  // one-pass files stay as they were
  const ModelInfo again = ModelInfoFromJson(ToJson(info), "again.pt");
  EXPECT_EQ(ToJson(again), ToJson(info));

  ModelInfo multi = info;
  multi.also_working_sizes = {768};
  EXPECT_EQ(ModelInfoFromJson(ToJson(multi), "multi.pt").also_working_sizes, std::vector<int>{768});
}

TEST(ModelInfo, BadDescriptionsNameTheFile) {
  auto with = [](const std::string& from, const std::string& to) {
    std::string text = kDescription;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  // Found by fuzz/model_info_fuzz: a float of 1e74 where an integer belongs.
  EXPECT_NE(RefusalOf(with("\"fpn_channels\": 64", "\"fpn_channels\": 1e74")).find("model.pt"),
            std::string::npos);
  EXPECT_NE(RefusalOf(with("0.6", "5.6")).find("probability threshold out of range"),
            std::string::npos);
  EXPECT_NE(RefusalOf(with("\"jointdq.segmenter/1\"", "5")).find("unsupported model format"),
            std::string::npos);
  EXPECT_NE(RefusalOf("{").find("corrupt model description"), std::string::npos);
  EXPECT_NE(RefusalOf(std::string(1000, '[')).find("nested deeper"), std::string::npos);
  EXPECT_NE(RefusalOf(with("1024", "100000")).find("working size out of range"), std::string::npos);
  const std::string sizes = "\"probability_threshold\"";
  EXPECT_NE(RefusalOf(with(sizes, "\"also_working_sizes\": [768, 9],\n" + sizes))
                .find("also_working_sizes: size out of range"),
            std::string::npos);
  EXPECT_NE(RefusalOf(with(sizes, "\"also_working_sizes\": 768,\n" + sizes)).find("must be a list"),
            std::string::npos);
  EXPECT_NE(RefusalOf(with(sizes, "\"also_working_sizes\": [1,2,3,4,5],\n" + sizes))
                .find("must be a list of at most 4"),
            std::string::npos);
}

}  // namespace
}  // namespace jointdq::segment

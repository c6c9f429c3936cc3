#include "segment/network.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <set>
#include <string>

#include "core/error.h"

namespace jointdq::segment {
namespace {

TEST(Network, OutputIsOneLogitPerPixel) {
  NetworkConfig c;
  c.base_width = 8;
  c.fpn_channels = 16;
  DamageSegmenter net(c);
  net->eval();
  torch::NoGradGuard g;
  const torch::Tensor y = net->forward(torch::randn({2, 3, 96, 160}));
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{2, 1, 96, 160}));
}

TEST(Network, EveryEncoderDepthBuilds) {
  for (const char* encoder : {"resnet18", "resnet34", "resnet50", "resnet101"}) {
    NetworkConfig c;
    c.encoder = encoder;
    c.base_width = 8;
    c.fpn_channels = 16;
    DamageSegmenter net(c);
    net->eval();
    torch::NoGradGuard g;
    EXPECT_EQ(net->forward(torch::randn({1, 3, 64, 64})).size(1), 1) << encoder;
  }
  NetworkConfig bad;
  bad.encoder = "vgg16";
  EXPECT_THROW(bad.Check(), InputError);
}

// Parameter names are the checkpoint format: renaming a module breaks every saved model.
TEST(Network, ParameterNamesAreStable) {
  NetworkConfig c;
  c.base_width = 8;
  c.fpn_channels = 16;
  c.head_stride = 4;
  DamageSegmenter net(c);
  std::set<std::string> names;
  for (const auto& item : net->named_parameters()) names.insert(item.key());
  for (const char* expected :
       {"encoder.stem.conv.weight", "encoder.stem.bn.weight", "encoder.layer1.0.body.0.conv.weight",
        "encoder.layer2.0.shortcut.0.conv.weight", "encoder.layer4.1.body.1.bn.bias",
        "fpn.lateral2.weight", "fpn.lateral5.bias", "fpn.smooth3.conv.weight",
        "head.level2.conv.weight", "head.fuse.conv.weight", "head.out.weight", "head.out.bias"}) {
    EXPECT_TRUE(names.count(expected)) << expected;
  }
  EXPECT_EQ(names.size(), 97u);  // resnet18 + FPN + head
}

TEST(Network, RefinedHeadNamesAreStable) {
  NetworkConfig c;
  c.base_width = 8;
  c.fpn_channels = 16;
  c.head_stride = 2;
  DamageSegmenter net(c);
  std::set<std::string> names;
  for (const auto& item : net->named_parameters()) names.insert(item.key());
  for (const char* expected : {"head.fuse.conv.weight", "refine.stem_lateral.conv.weight",
                               "refine.half.bn.bias", "refine.out.weight", "refine.out.bias"}) {
    EXPECT_TRUE(names.count(expected)) << expected;
  }
  EXPECT_FALSE(names.count("head.out.weight"));
  EXPECT_EQ(names.size(), 95u + 8u);  // the stride-4 network without head.out, plus refine
  // Both heads give one logit per input pixel.
  net->eval();
  torch::NoGradGuard g;
  EXPECT_EQ(net->forward(torch::randn({1, 3, 64, 96})).sizes(),
            (std::vector<int64_t>{1, 1, 64, 96}));
  NetworkConfig bad = c;
  bad.head_stride = 1;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(Network, StagedParameterGroupsNest) {
  NetworkConfig c;
  c.base_width = 8;
  c.fpn_channels = 16;
  DamageSegmenter net(c);
  const size_t heads = net->HeadParameters().size();
  const size_t stage4 = net->Stage4UpParameters().size();
  const size_t all = net->parameters().size();
  EXPECT_GT(heads, 0u);
  EXPECT_GT(stage4, heads);
  EXPECT_GT(all, stage4);
}

TEST(Network, MobileNetV2EncoderFeedsTheSameDecoder) {
  NetworkConfig config;
  config.encoder = "mobilenetv2";
  DamageSegmenter net(config);
  EXPECT_EQ(net->forward(torch::zeros({2, 3, 96, 128})).sizes(),
            (std::vector<int64_t>{2, 1, 96, 128}));
  std::set<std::string> names;
  for (const auto& item : net->named_parameters()) names.insert(item.key());
  for (const char* name : {"encoder.stem.conv.weight", "encoder.blocks.0.depthwise.conv.weight",
                           "encoder.blocks.1.expand.bn.weight", "encoder.blocks.16.project.bn.bias",
                           "encoder.last.conv.weight", "fpn.lateral5.weight", "refine.out.bias"}) {
    EXPECT_EQ(names.count(name), 1u) << name;
  }
  EXPECT_EQ(names.count("encoder.blocks.0.expand.conv.weight"), 0u);  // block 0 does not expand
  // "Stage 4 and up": the stride-16 and stride-32 blocks (6-16) and the last 1x1 convolution.
  const size_t heads = net->HeadParameters().size();
  const size_t stage4 = net->Stage4UpParameters().size();
  // Blocks 6-16 have 9 tensors each (3 convs, 3 batch norms of 2), the last layer 3.
  EXPECT_EQ(stage4 - heads, 11u * 9u + 3u);
  EXPECT_LT(stage4, net->parameters().size());
}

}  // namespace
}  // namespace jointdq::segment

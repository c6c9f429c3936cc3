#include "segment/train.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "segment/model_file.h"
#include "segment/predictor.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;

// A small mask-folder dataset: grey speckled concrete with dark reddish-brown damage blobs.
fs::path MakeDataset(const std::string& name, int count) {
  const fs::path dir = fs::temp_directory_path() / ("jointdq_train_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "masks");
  std::mt19937 rng(5);
  for (int i = 0; i < count; ++i) {
    cv::Mat img(64, 96, CV_8UC3), mask = cv::Mat::zeros(64, 96, CV_8U);
    cv::randn(img, cv::Scalar(140, 140, 135), cv::Scalar(12, 12, 12));
    const cv::Point c(15 + static_cast<int>(rng() % 66), 12 + static_cast<int>(rng() % 40));
    const cv::Size axes(6 + static_cast<int>(rng() % 8), 4 + static_cast<int>(rng() % 6));
    cv::ellipse(img, c, axes, 0, 0, 360, cv::Scalar(40, 60, 90), cv::FILLED);
    cv::ellipse(mask, c, axes, 0, 0, 360, 255, cv::FILLED);
    char stem[16];
    std::snprintf(stem, sizeof(stem), "%04d", i);
    cv::imwrite((dir / "images" / (std::string(stem) + ".png")).string(), img);
    cv::imwrite((dir / "masks" / (std::string(stem) + ".png")).string(), mask);
  }
  return dir;
}

TrainOptions SmallOptions(const fs::path& data, const fs::path& out) {
  TrainOptions o;
  o.data = {data};
  o.out_dir = out;
  o.network.base_width = 8;
  o.network.fpn_channels = 16;
  o.working_size = 96;
  o.augment.crop_size = 64;
  o.batch_size = 4;
  o.steps_per_epoch = 8;
  o.epochs = 3;
  o.threads = 2;
  o.val_fraction = 0.2;
  return o;
}

TEST(Train, LearnsCheckpointsAndResumes) {
  const fs::path data = MakeDataset("learn", 10);
  const fs::path out = fs::temp_directory_path() / "jointdq_train_test_out";
  fs::remove_all(out);
  TrainOptions o = SmallOptions(data, out);
  const TrainResult r = Train(o);
  ASSERT_EQ(r.history.size(), 3u);
  EXPECT_LT(r.history.back().train_loss, r.history.front().train_loss);
  for (const char* f : {"model.pt", "history.csv", "curves.png", "checkpoint/model.pt",
                        "checkpoint/optimizer.pt", "checkpoint/state.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_FALSE(cv::imread((out / "curves.png").string()).empty());

  o.epochs = 4;
  o.resume = true;
  const TrainResult resumed = Train(o);
  ASSERT_EQ(resumed.history.size(), 4u);
  EXPECT_DOUBLE_EQ(resumed.history[0].train_loss, r.history[0].train_loss);

  // The saved model loads and predicts probabilities at full resolution.
  DamagePredictor predictor = DamagePredictor::FromFile(out / "model.pt", "cpu");
  const cv::Mat p = predictor.Predict(cv::imread((data / "images" / "0000.png").string()));
  EXPECT_EQ(p.size(), cv::Size(96, 64));
  EXPECT_EQ(p.type(), CV_32F);

  // Weights of another architecture are refused, naming the file.
  for (const char* encoder : {"resnet50", "resnet18"}) {
    NetworkConfig other;
    other.encoder = encoder;
    other.base_width = encoder == std::string("resnet18") ? 16 : 8;
    other.fpn_channels = 16;
    DamageSegmenter wrong(other);
    try {
      LoadWeightsInto(out / "model.pt", wrong);
      FAIL() << encoder;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("model.pt"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("differs from the one being trained"),
                std::string::npos);
    }
  }

  // A resnet34 network of the same widths starts from it and computes the same probabilities:
  // the blocks resnet18 lacks start as identities.
  const LoadedModel small = LoadModel(out / "model.pt");
  NetworkConfig deeper_config = small.info.network;
  deeper_config.encoder = "resnet34";
  DamageSegmenter deeper(deeper_config);
  LoadWeightsInto(out / "model.pt", deeper);
  DamageSegmenter reference = small.net;
  reference->eval();
  deeper->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({1, 3, 64, 96});
  const torch::Tensor a = reference->forward(x), b = deeper->forward(x);
  ASSERT_EQ(a.sizes(), b.sizes());
  EXPECT_LT((a - b).abs().max().item<float>(), 1e-4f);
  EXPECT_GT(a.abs().max().item<float>(), 1e-3f);  // not a trivially zero output
  size_t small_params = 0, deeper_params = 0;
  for (const auto& p : reference->parameters()) small_params += p.numel();
  for (const auto& p : deeper->parameters()) deeper_params += p.numel();
  EXPECT_GT(deeper_params, small_params);
}

TEST(Train, DivergingLossStopsWithAClearMessage) {
  const fs::path data = MakeDataset("diverge", 6);
  TrainOptions o = SmallOptions(data, fs::temp_directory_path() / "jointdq_train_test_diverge");
  o.optimizer = "sgd";
  o.schedule = "constant";
  o.learning_rate = 1e12;
  o.epochs = 2;
  try {
    (void)Train(o);
    FAIL() << "expected divergence";
  } catch (const TrainingDiverged& e) {
    EXPECT_NE(std::string(e.what()).find("lower --lr"), std::string::npos);
  }
}

TEST(Train, BadInputs) {
  TrainOptions o = SmallOptions(fs::temp_directory_path() / "jointdq_no_such_dataset",
                                fs::temp_directory_path() / "jointdq_train_test_bad");
  EXPECT_THROW((void)Train(o), InputError);
  const fs::path empty = fs::temp_directory_path() / "jointdq_train_test_empty";
  fs::remove_all(empty);
  fs::create_directories(empty / "images");
  fs::create_directories(empty / "masks");
  o.data = {empty};
  EXPECT_THROW((void)Train(o), InputError);
  o.data = {MakeDataset("opts", 4)};
  o.epochs = 0;
  EXPECT_THROW(o.Check(), InputError);
  o.epochs = 1;
  o.dice_over = "pixel";
  EXPECT_THROW(o.Check(), InputError);
  o.dice_over = "crop";
  o.init_from = fs::temp_directory_path() / "jointdq_no_such_model.pt";
  try {
    o.Check();
    ADD_FAILURE() << "a missing --init-from model was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jointdq_no_such_model.pt"), std::string::npos);
  }
  // A model file that is not one is refused before the output folder is made.
  const fs::path not_model = fs::temp_directory_path() / "jointdq_train_test_not_a_model.pt";
  std::ofstream(not_model) << "not a model";
  o.init_from = not_model;
  o.out_dir = fs::temp_directory_path() / "jointdq_train_test_bad_init";
  fs::remove_all(o.out_dir);
  EXPECT_THROW((void)Train(o), InputError);
  EXPECT_FALSE(fs::exists(o.out_dir));
}

TEST(ModelFile, NotAModel) {
  const fs::path p = fs::temp_directory_path() / "jointdq_not_a_model.pt";
  std::ofstream(p) << "hello";
  try {
    (void)LoadModel(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a jointdq model"), std::string::npos);
  }
  EXPECT_THROW((void)LoadModel(fs::temp_directory_path() / "jointdq_missing.pt"), InputError);
}

// A small model with its own random weights, written to `name`.
fs::path SmallModelFile(const std::string& name, int fpn_channels, std::uint64_t seed) {
  torch::manual_seed(seed);
  ModelInfo info;
  info.network.base_width = 8;
  info.network.fpn_channels = fpn_channels;
  info.working_size = 96;
  info.probability_threshold = 0.4 + 0.01 * static_cast<double>(seed);
  info.training = {{"seed", seed}};
  DamageSegmenter net(info.network);
  const fs::path p = fs::temp_directory_path() / ("jointdq_average_" + name + ".pt");
  SaveModel(p, net, info);
  return p;
}

TEST(ModelFile, AverageModelsBlendsEveryWeight) {
  const fs::path a = SmallModelFile("a", 16, 1), b = SmallModelFile("b", 16, 2);
  const LoadedModel ma = LoadModel(a), mb = LoadModel(b);
  const LoadedModel blend = AverageModels(a, b, 0.25);
  std::map<std::string, torch::Tensor> pa, pb;
  for (const auto& item : ma.net->named_parameters()) pa[item.key()] = item.value();
  for (const auto& item : mb.net->named_parameters()) pb[item.key()] = item.value();
  size_t checked = 0, differing = 0;
  for (const auto& item : blend.net->named_parameters()) {
    const torch::Tensor expected = 0.75 * pa.at(item.key()) + 0.25 * pb.at(item.key());
    EXPECT_TRUE(torch::allclose(item.value(), expected, 1e-5, 1e-6)) << item.key();
    ++checked;
    // Convolution weights start random, batch norms' at one: the former tell the models apart.
    differing += !torch::allclose(pa.at(item.key()), pb.at(item.key()));
  }
  EXPECT_GT(checked, 10u);
  EXPECT_GT(differing, 5u);
  // Weight 0 is the first model, its description the second's with the blend recorded.
  const LoadedModel first = AverageModels(a, b, 0);
  for (const auto& item : first.net->named_parameters())
    EXPECT_TRUE(torch::equal(item.value(), pa.at(item.key()))) << item.key();
  EXPECT_DOUBLE_EQ(blend.info.probability_threshold, mb.info.probability_threshold);
  EXPECT_DOUBLE_EQ(blend.info.training["averaged"]["weight_second"].get<double>(), 0.25);
  EXPECT_EQ(blend.info.training["averaged"]["second_training"]["seed"].get<int>(), 2);
}

TEST(ModelFile, AverageModelsRefusesBadInput) {
  const fs::path a = SmallModelFile("a", 16, 1), other = SmallModelFile("wide", 32, 3);
  try {
    (void)AverageModels(a, other, 0.5);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)AverageModels(a, a, 1.5), InputError);
  EXPECT_THROW((void)AverageModels(a, a, -0.1), InputError);
  EXPECT_THROW((void)AverageModels(a, fs::temp_directory_path() / "jointdq_missing.pt", 0.5),
               InputError);
}

}  // namespace
}  // namespace jointdq::segment

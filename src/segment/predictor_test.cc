#include "segment/predictor.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "segment/segment_images.h"

namespace jointdq::segment {
namespace {

// An untrained small segmenter: its output is not mirror-symmetric, so a misaligned mirrored
// pass shows.
LoadedModel SmallModel(int working_size) {
  torch::manual_seed(3);
  NetworkConfig config;
  config.base_width = 8;
  config.fpn_channels = 16;
  ModelInfo info;
  info.network = config;
  info.working_size = working_size;
  return {DamageSegmenter(config), info};
}

DamagePredictor SmallPredictor(int working_size) {
  const LoadedModel m = SmallModel(working_size);
  return DamagePredictor(m.net, m.info, torch::kCPU);
}

cv::Mat NoiseImage(int width, int height) {
  cv::Mat img(height, width, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
  return img;
}

TEST(Predictor, FlipAverageIsTheMeanOfThePictureAndItsMirror) {
  DamagePredictor predictor = SmallPredictor(128);
  const cv::Mat img = NoiseImage(128, 64);  // no padding at the working size
  const cv::Mat plain = predictor.Predict(img);
  cv::Mat mirrored_img, mirrored;
  cv::flip(img, mirrored_img, 1);
  cv::flip(predictor.Predict(mirrored_img), mirrored, 1);
  ASSERT_GT(cv::norm(plain, mirrored, cv::NORM_INF), 1e-4);  // the test can tell them apart

  PredictOptions o;
  o.flip_average = true;
  predictor.set_options(o);
  const cv::Mat averaged = predictor.Predict(img);
  EXPECT_LT(cv::norm(averaged, 0.5 * (plain + mirrored), cv::NORM_INF), 1e-5);

  // Padded widths keep the picture's size.
  EXPECT_EQ(predictor.Predict(NoiseImage(100, 60)).size(), cv::Size(100, 60));
}

// model_turn: the model sees the picture turned and its result is turned back, so segmenting a
// picture with a turn gives what segmenting the turned picture gives, turned back.
TEST(Predictor, SegmentingWithAModelTurnIsSegmentingTheTurnedPicture) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "jointdq_predictor_model_turn";
  fs::remove_all(dir);
  fs::create_directories(dir / "as_is");
  fs::create_directories(dir / "turned");
  const cv::Mat img = NoiseImage(128, 64);
  const PixelTurn turn{90, false};
  cv::imwrite((dir / "as_is" / "f.png").string(), img);
  cv::imwrite((dir / "turned" / "f.png").string(), ApplyTurn(img, turn));
  const LoadedModel model = SmallModel(128);
  auto segment = [&](const std::string& in, const PixelTurn& t) {
    SegmentOptions o;
    o.out_dir = dir / ("out_" + in + std::to_string(t.cw_degrees));
    o.quiet = true;
    o.threads = 1;
    o.model_turn = t;
    (void)SegmentImages({dir / in / "f.png"}, o, model);
    return cv::imread((o.out_dir / "probability" / "f.png").string(), cv::IMREAD_GRAYSCALE);
  };
  const cv::Mat with_turn = segment("as_is", turn);
  const cv::Mat plain = segment("as_is", PixelTurn{});
  const cv::Mat of_turned = segment("turned", PixelTurn{});
  ASSERT_EQ(with_turn.size(), img.size());  // the outputs keep the picture's orientation
  ASSERT_GT(cv::norm(plain, with_turn, cv::NORM_INF), 0);  // the test can tell them apart
  EXPECT_EQ(cv::norm(with_turn, ApplyTurn(of_turned, turn.Inverse()), cv::NORM_INF), 0);
  fs::remove_all(dir);
}

TEST(Predictor, WorkingSizeOverridesTheModels) {
  DamagePredictor predictor = SmallPredictor(64);
  const cv::Mat img = NoiseImage(256, 128);
  const cv::Mat coarse = predictor.Predict(img);
  PredictOptions o;
  o.working_size = 256;
  predictor.set_options(o);
  const cv::Mat fine = predictor.Predict(img);
  EXPECT_EQ(fine.size(), img.size());
  EXPECT_GT(cv::norm(coarse, fine, cv::NORM_INF), 1e-4);

  for (int bad : {-1, 10, 100000}) {
    o.working_size = bad;
    EXPECT_THROW(predictor.set_options(o), InputError) << bad;
  }
}

// One pass of `predictor` at working size `size` (its options are reset afterwards).
cv::Mat PredictAtSize(DamagePredictor& predictor, const cv::Mat& img, int size) {
  PredictOptions o;
  o.working_size = size;
  predictor.set_options(o);
  cv::Mat p = predictor.Predict(img);
  predictor.set_options(PredictOptions{});
  return p;
}

// --also-working-size: the probabilities at the model's size and at each extra size, averaged at
// the picture's size; the model's own size comes first unless --working-size is given.
TEST(Predictor, AlsoWorkingSizesAverageTheScales) {
  DamagePredictor predictor = SmallPredictor(64);
  const cv::Mat img = NoiseImage(256, 128);
  const cv::Mat at64 = predictor.Predict(img);
  const cv::Mat at128 = PredictAtSize(predictor, img, 128);
  const cv::Mat at256 = PredictAtSize(predictor, img, 256);
  ASSERT_GT(cv::norm(at64, at256, cv::NORM_INF), 1e-4);

  PredictOptions o;
  o.also_sizes = {256};
  predictor.set_options(o);
  EXPECT_LT(cv::norm(predictor.Predict(img), 0.5 * (at64 + at256), cv::NORM_INF), 1e-5);
  o.working_size = 128;
  o.also_sizes = {64, 256};
  predictor.set_options(o);
  const cv::Mat three = predictor.Predict(img);
  EXPECT_EQ(three.size(), img.size());
  EXPECT_LT(cv::norm(three, (at64 + at128 + at256) / 3.0, cv::NORM_INF), 1e-5);

  for (int bad : {0, -5, 10, 100000}) {
    o.also_sizes = {256, bad};
    EXPECT_THROW(predictor.set_options(o), InputError) << bad;
  }
}

// A model calibrated at several sizes (ModelInfo::also_working_sizes) is run at all of them by
// default; --also-working-size replaces them, 0 runs the one pass, and another --working-size
// drops them (they were calibrated with the model's own).
TEST(Predictor, TheModelsOwnFurtherSizesAreTheDefault) {
  LoadedModel m = SmallModel(64);
  DamagePredictor single(m.net, m.info, torch::kCPU);
  const cv::Mat img = NoiseImage(256, 128);
  const cv::Mat at64 = single.Predict(img);
  const cv::Mat at128 = PredictAtSize(single, img, 128);
  const cv::Mat at256 = PredictAtSize(single, img, 256);

  m.info.also_working_sizes = {256};
  DamagePredictor multi(m.net, m.info, torch::kCPU);
  EXPECT_EQ(multi.WorkingSizes(), (std::vector<int>{64, 256}));
  EXPECT_LT(cv::norm(multi.Predict(img), 0.5 * (at64 + at256), cv::NORM_INF), 1e-5);
  PredictOptions o;
  o.also_sizes = {0};
  multi.set_options(o);
  EXPECT_EQ(multi.WorkingSizes(), (std::vector<int>{64}));
  EXPECT_LT(cv::norm(multi.Predict(img), at64, cv::NORM_INF), 1e-6);
  o.also_sizes = {128};
  multi.set_options(o);
  EXPECT_LT(cv::norm(multi.Predict(img), 0.5 * (at64 + at128), cv::NORM_INF), 1e-5);
  o.also_sizes.clear();
  o.working_size = 128;
  multi.set_options(o);
  EXPECT_EQ(multi.WorkingSizes(), (std::vector<int>{128}));
  o.working_size = 0;
  o.also_sizes = {0, 0};  // 0 stands alone
  EXPECT_THROW(multi.set_options(o), InputError);
}

}  // namespace
}  // namespace jointdq::segment

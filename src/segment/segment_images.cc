#include "segment/segment_images.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/image_files.h"
#include "io/image_header.h"
#include "segment/images.h"
#include "segment/model_file.h"
#include "segment/predictor.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;

void WriteImage(const fs::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(".png", image, buf)) throw FileError(path, "cannot encode the PNG");
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  });
}

}  // namespace

void SegmentOptions::Check() const {
  if (out_dir.empty()) throw InputError("--out is required");
  if (batch_size < 1) throw InputError("--batch must be at least 1");
  if (threads < 0) throw InputError("--threads must be 0 (all cores) or more");
  if (threshold > 1) throw InputError("--threshold is a probability in [0, 1]");
  predict.Check();
}

std::vector<fs::path> ExpandImageArguments(const std::vector<fs::path>& args) {
  std::vector<fs::path> out;
  for (const fs::path& a : args) {
    std::error_code ec;
    if (fs::is_directory(a, ec)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(a)) {
        if (e.is_regular_file() && IsImageFile(e.path())) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());
      if (files.empty())
        throw FileError(a, "the folder holds no images (" + ImageExtensionsText() + ")");
      out.insert(out.end(), files.begin(), files.end());
    } else if (!fs::exists(a, ec)) {
      throw FileError(a, "no such image");
    } else {
      out.push_back(a);
    }
  }
  if (out.empty()) throw InputError("no images given");
  return out;
}

SegmentSummary SegmentImages(const std::vector<fs::path>& images, const SegmentOptions& o) {
  return SegmentImages(images, o, {});
}

SegmentSummary SegmentImages(const std::vector<fs::path>& images, const SegmentOptions& o,
                             LoadedModel model) {
  o.Check();
  std::map<std::string, fs::path> by_stem;
  for (const fs::path& p : images) {
    auto [it, inserted] = by_stem.emplace(p.stem().string(), p);
    if (!inserted) {
      throw FileError(p, "has the same name stem as " + it->second.string() +
                             ": outputs would overwrite each other");
    }
  }
  // Before any output exists: every input is there and has a decoder (its signature; a picture
  // that is cut short still fails when it is read, after the earlier ones are written whole).
  for (const fs::path& p : images) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) throw FileError(p, "no such image");
    if (!cv::haveImageReader(p.string())) {
      throw FileError(p, "cannot decode the image (corrupt or unsupported format)");
    }
    CheckImageSize(p);  // over the pixel limit: refused before any output folder exists
  }
  SetThreads(o.threads);
  if (!model.net) model = LoadModel(o.model.empty() ? DefaultModelPath() : o.model);
  DamagePredictor predictor(model.net, model.info, ResolveDevice(o.device));
  predictor.set_options(o.predict);
  const double threshold = o.threshold >= 0 ? o.threshold : predictor.info().probability_threshold;
  for (const char* sub : {"masks", "colored", "probability"}) {
    std::error_code ec;
    fs::create_directories(o.out_dir / sub, ec);
    if (ec) throw FileError(o.out_dir / sub, "cannot create the folder: " + ec.message());
  }
  SegmentSummary summary;
  std::optional<Progress> progress;
  if (!o.quiet) progress.emplace("segment", images.size());
  const auto t0 = std::chrono::steady_clock::now();
  double damage_fraction = 0;
  for (size_t start = 0; start < images.size();) {
    // A batch: consecutive images of one size.
    std::vector<cv::Mat> batch{ReadImageBgr(images[start])};
    size_t end = start + 1;
    while (end < images.size() && batch.size() < static_cast<size_t>(o.batch_size)) {
      cv::Mat next = ReadImageBgr(images[end]);
      if (next.size() != batch.front().size()) break;
      batch.push_back(std::move(next));
      ++end;
    }
    std::vector<cv::Mat> probability;
    if (o.model_turn.Identity()) {
      probability = predictor.Predict(batch);
    } else {
      std::vector<cv::Mat> turned;
      for (const cv::Mat& image : batch) turned.push_back(ApplyTurn(image, o.model_turn));
      probability = predictor.Predict(turned);
      for (cv::Mat& p : probability) p = ApplyTurn(p, o.model_turn.Inverse());
    }
    for (size_t k = 0; k < batch.size(); ++k) {
      const std::string stem = images[start + k].stem().string();
      cv::Mat mask = probability[k] >= threshold;
      cv::Mat colored = batch[k].clone();
      colored.setTo(cv::Scalar(0, 0, 255), mask);  // BGR: RGB (255, 0, 0)
      cv::Mat prob;
      if (o.probability_16bit) {
        probability[k].convertTo(prob, CV_16U, 65535.0);
      } else {
        probability[k].convertTo(prob, CV_8U, 255.0);
      }
      WriteImage(o.out_dir / "masks" / (stem + ".png"), mask);
      WriteImage(o.out_dir / "colored" / (stem + ".png"), colored);
      WriteImage(o.out_dir / "probability" / (stem + ".png"), prob);
      damage_fraction += cv::countNonZero(mask) / static_cast<double>(mask.total());
    }
    start = end;
    if (progress) progress->Update(start);
  }
  if (progress) progress->Finish();
  summary.images = images.size();
  summary.seconds_per_image =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / images.size();
  summary.mean_damage_fraction = damage_fraction / images.size();
  return summary;
}

}  // namespace jointdq::segment

#include "segment/evaluate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "io/annotations.h"
#include "segment/images.h"

namespace jointdq::segment {
namespace {

namespace fs = std::filesystem;

// stem -> mask file, for a folder of PNGs or a folder with masks/.
std::map<std::string, fs::path> MaskFiles(const fs::path& dir) {
  fs::path folder = fs::is_directory(dir / "masks") ? dir / "masks" : dir;
  std::map<std::string, fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.is_regular_file() && e.path().extension() == ".png")
      files[e.path().stem().string()] = e.path();
  }
  if (files.empty()) throw FileError(folder, "holds no mask PNGs");
  return files;
}

cv::Mat ReadMask(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw FileError(p, "cannot read the mask");
  return m;
}

double NanToZero(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

Evaluation2d Evaluate2d(const fs::path& pred, const fs::path& truth) {
  std::error_code ec;
  if (!fs::is_directory(pred, ec)) throw FileError(pred, "--pred must be a folder of masks");
  const auto predicted = MaskFiles(pred);

  // Ground truth: mask folders directly; annotations are rasterised at the prediction's size.
  std::map<std::string, fs::path> truth_masks;
  std::map<std::string, AnnotatedImage> truth_annotations;
  const bool has_annotation_file = fs::is_regular_file(truth / "annotations.via.json", ec) ||
                                   fs::is_regular_file(truth / "annotations.coco.json", ec);
  if (fs::is_directory(truth, ec) &&
      (fs::is_directory(truth / "masks", ec) || !has_annotation_file)) {
    truth_masks = MaskFiles(truth);
  } else {
    for (AnnotatedImage& a : ReadAnnotatedImages(truth))
      truth_annotations[a.image.stem().string()] = a;
  }

  Evaluation2d e;
  for (const auto& [stem, pred_path] : predicted) {
    const cv::Mat p = ReadMask(pred_path);
    cv::Mat t;
    if (!truth_masks.empty()) {
      auto it = truth_masks.find(stem);
      if (it == truth_masks.end())
        throw FileError(pred_path, "has no ground-truth mask named " + stem + ".png");
      t = ReadMask(it->second);
    } else {
      auto it = truth_annotations.find(stem);
      if (it == truth_annotations.end())
        throw FileError(pred_path, "has no ground-truth annotation for " + stem);
      t = ReadDamageMask(it->second, p.size());
    }
    if (t.size() != p.size()) {
      throw FileError(pred_path, "prediction and ground truth differ in size");
    }
    cv::Mat pc = p.isContinuous() ? p : p.clone(), tc = t.isContinuous() ? t : t.clone();
    ImageScore s;
    s.name = stem;
    s.pixels = CompareMasks(std::span<const std::uint8_t>(pc.data, pc.total()),
                            std::span<const std::uint8_t>(tc.data, tc.total()));
    s.scores = Score(s.pixels);
    e.images.push_back(s);
  }
  ConfusionArea total;
  for (const ImageScore& s : e.images) {
    total += s.pixels;
    e.mean_iou += s.scores.iou;
    e.mean_f1 += s.scores.f1;
    if (s.pixels.tp + s.pixels.fn > 0) {
      e.mean_recall += s.scores.recall;
      e.mean_error += s.scores.error;
      ++e.images_with_damage;
    }
  }
  const double n = static_cast<double>(e.images.size());
  e.mean_iou /= n;
  e.mean_f1 /= n;
  if (e.images_with_damage > 0) {
    e.mean_recall /= e.images_with_damage;
    e.mean_error /= e.images_with_damage;
  }
  e.pooled = Score(total);
  return e;
}

nlohmann::json ToJson(const Evaluation2d& e) {
  nlohmann::json images = nlohmann::json::array();
  for (const ImageScore& s : e.images) {
    const bool has_gt = s.pixels.tp + s.pixels.fn > 0;
    images.push_back(
        {{"image", s.name},
         {"recall", has_gt ? nlohmann::json(s.scores.recall) : nlohmann::json(nullptr)},
         {"error", has_gt ? nlohmann::json(s.scores.error) : nlohmann::json(nullptr)},
         {"iou", s.scores.iou},
         {"f1", s.scores.f1},
         {"tp_px", s.pixels.tp},
         {"fp_px", s.pixels.fp},
         {"fn_px", s.pixels.fn}});
  }
  return {{"schema", "jointdq.evaluate2d/1"},
          {"images", images},
          {"mean_recall", e.mean_recall},
          {"mean_error", e.mean_error},
          {"mean_iou", e.mean_iou},
          {"mean_f1", e.mean_f1},
          {"images_total", e.images.size()},
          {"images_with_damage", e.images_with_damage},
          {"pooled",
           {{"recall", NanToZero(e.pooled.recall)},
            {"error", NanToZero(e.pooled.error)},
            {"iou", e.pooled.iou},
            {"f1", e.pooled.f1}}}};
}

std::string FormatTable(const Evaluation2d& e) {
  std::ostringstream s;
  char line[160];
  std::snprintf(line, sizeof(line), "%-28s %8s %8s %8s %8s\n", "image", "recall", "error", "IoU",
                "F1");
  s << line;
  for (const ImageScore& i : e.images) {
    const bool has_gt = i.pixels.tp + i.pixels.fn > 0;
    char r[16] = "-", er[16] = "-";
    if (has_gt) {
      std::snprintf(r, sizeof(r), "%.1f%%", 100 * i.scores.recall);
      std::snprintf(er, sizeof(er), "%.1f%%", 100 * i.scores.error);
    }
    std::snprintf(line, sizeof(line), "%-28s %8s %8s %8.3f %8.3f\n", i.name.substr(0, 28).c_str(),
                  r, er, i.scores.iou, i.scores.f1);
    s << line;
  }
  std::snprintf(line, sizeof(line), "%-28s %7.1f%% %7.1f%% %8.3f %8.3f\n", "mean per image",
                100 * e.mean_recall, 100 * e.mean_error, e.mean_iou, e.mean_f1);
  s << line;
  std::snprintf(line, sizeof(line), "%-28s %7.1f%% %7.1f%% %8.3f %8.3f\n", "all pixels pooled",
                100 * NanToZero(e.pooled.recall), 100 * NanToZero(e.pooled.error), e.pooled.iou,
                e.pooled.f1);
  s << line;
  return s.str();
}

}  // namespace jointdq::segment

#include "synth/annotations.h"

#include <opencv2/imgproc.hpp>

namespace jointdq::synth {

std::vector<MaskPolygon> MaskPolygons(std::span<const std::uint8_t> mask, int width, int height) {
  cv::Mat m(height, width, CV_8U, const_cast<std::uint8_t*>(mask.data()));
  cv::Mat binary = m > 0;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  std::vector<MaskPolygon> out;
  for (int c = 1; c < n; ++c) {
    cv::Mat component = labels == c;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(component, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    if (contours.empty()) continue;
    size_t best = 0;
    for (size_t k = 1; k < contours.size(); ++k) {
      if (contours[k].size() > contours[best].size()) best = k;
    }
    MaskPolygon p;
    for (const cv::Point& q : contours[best]) {
      p.xs.push_back(q.x);
      p.ys.push_back(q.y);
    }
    if (p.xs.size() < 3) {  // a one- or two-pixel blob: its pixel square
      const int x = stats.at<int>(c, cv::CC_STAT_LEFT), y = stats.at<int>(c, cv::CC_STAT_TOP);
      const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
      p.xs = {x, x + w - 1, x + w - 1, x};
      p.ys = {y, y, y + h - 1, y + h - 1};
    }
    p.area_px = stats.at<int>(c, cv::CC_STAT_AREA);
    p.bbox[0] = stats.at<int>(c, cv::CC_STAT_LEFT);
    p.bbox[1] = stats.at<int>(c, cv::CC_STAT_TOP);
    p.bbox[2] = stats.at<int>(c, cv::CC_STAT_WIDTH);
    p.bbox[3] = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    out.push_back(std::move(p));
  }
  return out;
}

nlohmann::ordered_json ViaAnnotations(const std::vector<AnnotatedImage>& images) {
  nlohmann::ordered_json via = nlohmann::ordered_json::object();
  for (const AnnotatedImage& img : images) {
    nlohmann::ordered_json regions = nlohmann::ordered_json::array();
    for (const MaskPolygon& p : img.polygons) {
      regions.push_back({{"shape_attributes",
                          {{"name", "polygon"}, {"all_points_x", p.xs}, {"all_points_y", p.ys}}},
                         {"region_attributes", {{"damage", "spall"}}}});
    }
    via[img.file_name + std::to_string(img.file_size)] = {
        {"filename", img.file_name},
        {"size", img.file_size},
        {"regions", regions},
        {"file_attributes", nlohmann::ordered_json::object()}};
  }
  return via;
}

nlohmann::ordered_json CocoAnnotations(const std::vector<AnnotatedImage>& images) {
  nlohmann::ordered_json coco;
  coco["info"] = {{"description", "jointdq synth: synthetic sawcut joints with exact damage masks"},
                  {"version", "1"}};
  coco["images"] = nlohmann::ordered_json::array();
  coco["annotations"] = nlohmann::ordered_json::array();
  int annotation_id = 1;
  for (size_t k = 0; k < images.size(); ++k) {
    const AnnotatedImage& img = images[k];
    const int image_id = static_cast<int>(k) + 1;
    coco["images"].push_back({{"id", image_id},
                              {"file_name", img.file_name},
                              {"width", img.width},
                              {"height", img.height}});
    for (const MaskPolygon& p : img.polygons) {
      std::vector<double> seg;
      for (size_t i = 0; i < p.xs.size(); ++i) {
        seg.push_back(p.xs[i]);
        seg.push_back(p.ys[i]);
      }
      coco["annotations"].push_back({{"id", annotation_id++},
                                     {"image_id", image_id},
                                     {"category_id", 1},
                                     {"segmentation", nlohmann::ordered_json::array({seg})},
                                     {"area", p.area_px},
                                     {"bbox", {p.bbox[0], p.bbox[1], p.bbox[2], p.bbox[3]}},
                                     {"iscrowd", 0}});
    }
  }
  coco["categories"] =
      nlohmann::ordered_json::array({{{"id", 1}, {"name", "damage"}, {"supercategory", "joint"}}});
  return coco;
}

}  // namespace jointdq::synth

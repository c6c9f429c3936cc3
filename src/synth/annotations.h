// Damage masks as polygon annotations in the formats training loaders read: VGG Image Annotator
// 2 (the paper's tool) and COCO instance segmentation.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace jointdq::synth {

struct MaskPolygon {
  std::vector<int> xs, ys;     // outer boundary, pixel coordinates
  double area_px = 0;          // pixels of the connected component
  int bbox[4] = {0, 0, 0, 0};  // x, y, width, height
};

// Outer boundaries of the 8-connected components of a 0/255 mask (holes are not represented;
// the PNG masks are the exact truth).
[[nodiscard]] std::vector<MaskPolygon> MaskPolygons(std::span<const std::uint8_t> mask, int width,
                                                    int height);

struct AnnotatedImage {
  std::string file_name;  // relative to the output folder, e.g. "images/0000.png"
  std::uintmax_t file_size = 0;
  int width = 0, height = 0;
  std::vector<MaskPolygon> polygons;
};

// VIA 2 "annotations JSON" export: {"<filename><size>": {filename, size, regions, ...}}.
[[nodiscard]] nlohmann::ordered_json ViaAnnotations(const std::vector<AnnotatedImage>& images);

// COCO instances with one category, "damage".
[[nodiscard]] nlohmann::ordered_json CocoAnnotations(const std::vector<AnnotatedImage>& images);

}  // namespace jointdq::synth

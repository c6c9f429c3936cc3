// Damage annotations of training and evaluation images, in the formats annotators use:
// VGG Image Annotator 2 JSON (project files and exported annotations; polygon, polyline, rect,
// circle, ellipse), COCO JSON (polygons, uncompressed and compressed RLE), and folders of images
// with mask PNGs. Every region counts as damage (jointdq segments one class).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace jointdq {

// A closed outline in pixel coordinates of the (EXIF-oriented) image: x right, y down.
using Polygon2d = std::vector<Eigen::Vector2d>;

// COCO run-length encoding: alternating runs of 0 and 1 in column-major pixel order.
struct RunLengthMask {
  int height = 0, width = 0;
  std::vector<std::uint32_t> counts;
};

struct AnnotatedImage {
  std::filesystem::path image;                  // resolved path of the image file
  std::vector<Polygon2d> polygons;              // damage outlines (VIA, COCO polygons)
  std::vector<RunLengthMask> rles;              // damage as COCO RLE
  std::filesystem::path mask;                   // or a mask image: non-zero pixels are damage
  int expected_width = 0, expected_height = 0;  // as the annotation file states them (0: unknown)
};

// Reads a VIA 2 JSON file. Image file names are resolved against `image_dir` (default: the JSON
// file's folder). Throws InputError naming the file for malformed JSON or missing fields.
[[nodiscard]] std::vector<AnnotatedImage> ReadViaAnnotations(
    const std::filesystem::path& json, const std::filesystem::path& image_dir = {});

// Reads a COCO JSON file; images without annotations are kept (all background).
[[nodiscard]] std::vector<AnnotatedImage> ReadCocoAnnotations(
    const std::filesystem::path& json, const std::filesystem::path& image_dir = {});

// Pairs DIR/images/<stem>.<ext> with DIR/masks/<stem>.png. Throws if an image has no mask.
[[nodiscard]] std::vector<AnnotatedImage> ReadMaskFolder(const std::filesystem::path& dir);

// Any of the above: a .json file is VIA or COCO (told apart by content); a folder holds
// images/ + masks/, or one annotations JSON (annotations.via.json, annotations.coco.json).
// Every referenced image must exist. Throws InputError for an empty dataset.
[[nodiscard]] std::vector<AnnotatedImage> ReadAnnotatedImages(const std::filesystem::path& source);

// Decodes COCO's compressed RLE string (the pycocotools 'counts' string format).
[[nodiscard]] std::vector<std::uint32_t> DecodeCocoRleString(const std::string& counts);

}  // namespace jointdq

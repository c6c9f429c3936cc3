#include "io/annotations.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "core/bounded_json.h"
#include "core/error.h"
#include "io/image_files.h"

namespace jointdq {
namespace {

using nlohmann::json;

json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open");
  BoundedJson j = ParseBoundedJson(in);
  if (!j.ok()) throw FileError(path, j.error);
  return std::move(j.value);
}

std::filesystem::path FolderOf(const std::filesystem::path& json_path,
                               const std::filesystem::path& image_dir) {
  if (!image_dir.empty()) return image_dir;
  return json_path.has_parent_path() ? json_path.parent_path() : std::filesystem::path(".");
}

// VIA region shape -> polygon (circles and ellipses as 32-gons).
Polygon2d ViaShapeToPolygon(const json& shape, const std::filesystem::path& source) {
  const std::string name = shape.value("name", "");
  Polygon2d poly;
  if (name == "polygon" || name == "polyline") {
    const auto& xs = shape.at("all_points_x");
    const auto& ys = shape.at("all_points_y");
    if (xs.size() != ys.size()) throw FileError(source, "polygon with unequal x and y counts");
    for (size_t i = 0; i < xs.size(); ++i)
      poly.emplace_back(xs[i].get<double>(), ys[i].get<double>());
  } else if (name == "rect") {
    const double x = shape.at("x").get<double>(), y = shape.at("y").get<double>();
    const double w = shape.at("width").get<double>(), h = shape.at("height").get<double>();
    poly = {{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}};
  } else if (name == "circle" || name == "ellipse") {
    const double cx = shape.at("cx").get<double>(), cy = shape.at("cy").get<double>();
    const double rx = name == "circle" ? shape.at("r").get<double>() : shape.at("rx").get<double>();
    const double ry = name == "circle" ? rx : shape.at("ry").get<double>();
    const double theta = name == "ellipse" ? shape.value("theta", 0.0) : 0.0;
    for (int k = 0; k < 32; ++k) {
      const double a = 2 * 3.14159265358979323846 * k / 32;
      const double ex = rx * std::cos(a), ey = ry * std::sin(a);
      poly.emplace_back(cx + ex * std::cos(theta) - ey * std::sin(theta),
                        cy + ex * std::sin(theta) + ey * std::cos(theta));
    }
  }  // points and unknown shapes carry no area
  return poly;
}

void RequireImage(const AnnotatedImage& a, const std::filesystem::path& source) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(a.image, ec)) {
    throw FileError(source, "refers to image '" + a.image.string() + "', which does not exist");
  }
}

}  // namespace

std::vector<std::uint32_t> DecodeCocoRleString(const std::string& s) {
  std::vector<std::uint32_t> counts;
  std::vector<long long> cnts;
  size_t p = 0;
  while (p < s.size()) {
    long long x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= s.size()) throw InputError("truncated COCO RLE string");
      const int c = static_cast<int>(s[p]) - 48;
      if (c < 0 || c > 63) throw InputError("invalid character in COCO RLE string");
      x |= static_cast<long long>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (k > 12) throw InputError("invalid COCO RLE string (run too long)");
      if (!more && (c & 0x10)) x |= -1LL << (5 * k);
    }
    if (cnts.size() > 2) x += cnts[cnts.size() - 2];
    if (x < 0) throw InputError("invalid COCO RLE string (negative run)");
    cnts.push_back(x);
  }
  for (long long c : cnts) counts.push_back(static_cast<std::uint32_t>(c));
  return counts;
}

std::vector<AnnotatedImage> ReadViaAnnotations(const std::filesystem::path& path,
                                               const std::filesystem::path& image_dir) {
  const json root = ReadJson(path);
  const std::filesystem::path folder = FolderOf(path, image_dir);
  const json& metadata = root.contains("_via_img_metadata") ? root["_via_img_metadata"] : root;
  if (!metadata.is_object()) throw FileError(path, "not a VIA annotation file");
  std::vector<AnnotatedImage> images;
  try {
    for (const auto& [key, entry] : metadata.items()) {
      if (!entry.is_object() || !entry.contains("filename")) {
        throw FileError(path, "entry '" + key + "' has no filename: not a VIA 2 annotation file");
      }
      AnnotatedImage a;
      a.image = folder / entry["filename"].get<std::string>();
      if (entry.contains("regions")) {
        const json& regions = entry["regions"];
        // VIA 1 stored regions as an object keyed by index; VIA 2 as an array.
        for (const auto& [rk, region] : regions.items()) {
          if (!region.contains("shape_attributes")) continue;
          Polygon2d poly = ViaShapeToPolygon(region["shape_attributes"], path);
          if (poly.size() >= 3) a.polygons.push_back(std::move(poly));
        }
      }
      RequireImage(a, path);
      images.push_back(std::move(a));
    }
  } catch (const json::exception& e) {
    throw FileError(path, std::string("malformed VIA annotations: ") + e.what());
  }
  return images;
}

std::vector<AnnotatedImage> ReadCocoAnnotations(const std::filesystem::path& path,
                                                const std::filesystem::path& image_dir) {
  const json root = ReadJson(path);
  const std::filesystem::path folder = FolderOf(path, image_dir);
  if (!root.is_object() || !root.contains("images") || !root.contains("annotations")) {
    throw FileError(path, "not a COCO file (needs 'images' and 'annotations')");
  }
  std::vector<AnnotatedImage> images;
  std::map<long long, size_t> index_of_id;
  try {
    for (const json& im : root["images"]) {
      AnnotatedImage a;
      a.image = folder / im.at("file_name").get<std::string>();
      a.expected_width = JsonInteger(im, "width", 0);
      a.expected_height = JsonInteger(im, "height", 0);
      RequireImage(a, path);
      index_of_id[JsonInteger<long long>(im.at("id"))] = images.size();
      images.push_back(std::move(a));
    }
    for (const json& ann : root["annotations"]) {
      const long long id = JsonInteger<long long>(ann.at("image_id"));
      auto it = index_of_id.find(id);
      if (it == index_of_id.end()) {
        throw FileError(path, "an annotation refers to image id " + std::to_string(id) +
                                  ", which is not in 'images'");
      }
      AnnotatedImage& a = images[it->second];
      const json& seg = ann.at("segmentation");
      if (seg.is_array()) {
        for (const json& flat : seg) {
          Polygon2d poly;
          for (size_t i = 0; i + 1 < flat.size(); i += 2) {
            poly.emplace_back(flat[i].get<double>(), flat[i + 1].get<double>());
          }
          if (poly.size() >= 3) a.polygons.push_back(std::move(poly));
        }
      } else if (seg.is_object()) {
        RunLengthMask rle;
        rle.height = JsonInteger(seg.at("size").at(0));
        rle.width = JsonInteger(seg.at("size").at(1));
        const json& counts = seg.at("counts");
        if (counts.is_string()) {
          try {
            rle.counts = DecodeCocoRleString(counts.get<std::string>());
          } catch (const InputError& e) {
            throw FileError(path, e.what());
          }
        } else {
          for (const json& c : counts) rle.counts.push_back(JsonInteger<std::uint32_t>(c));
        }
        a.rles.push_back(std::move(rle));
      }
    }
  } catch (const json::exception& e) {
    throw FileError(path, std::string("malformed COCO annotations: ") + e.what());
  }
  return images;
}

std::vector<AnnotatedImage> ReadMaskFolder(const std::filesystem::path& dir) {
  const auto images_dir = dir / "images";
  const auto masks_dir = dir / "masks";
  std::error_code ec;
  if (!std::filesystem::is_directory(images_dir, ec) ||
      !std::filesystem::is_directory(masks_dir, ec)) {
    throw FileError(dir, "expected the folders images/ and masks/");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(images_dir)) {
    if (e.is_regular_file() && IsImageFile(e.path())) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::vector<AnnotatedImage> images;
  for (const auto& f : files) {
    AnnotatedImage a;
    a.image = f;
    a.mask = masks_dir / (f.stem().string() + ".png");
    if (!std::filesystem::is_regular_file(a.mask, ec)) {
      throw FileError(f, "has no mask: expected " + a.mask.string());
    }
    images.push_back(std::move(a));
  }
  return images;
}

std::vector<AnnotatedImage> ReadAnnotatedImages(const std::filesystem::path& source) {
  std::error_code ec;
  if (!std::filesystem::exists(source, ec)) throw FileError(source, "no such file or folder");
  std::vector<AnnotatedImage> images;
  if (std::filesystem::is_directory(source, ec)) {
    if (std::filesystem::is_directory(source / "images", ec) &&
        std::filesystem::is_directory(source / "masks", ec)) {
      images = ReadMaskFolder(source);
    } else if (std::filesystem::is_regular_file(source / "annotations.via.json", ec)) {
      images = ReadViaAnnotations(source / "annotations.via.json");
    } else if (std::filesystem::is_regular_file(source / "annotations.coco.json", ec)) {
      images = ReadCocoAnnotations(source / "annotations.coco.json");
    } else {
      throw FileError(source,
                      "no images/ + masks/ folders and no annotations.via.json or "
                      "annotations.coco.json");
    }
  } else {
    const json root = ReadJson(source);
    if (root.is_object() && root.contains("images") && root.contains("annotations")) {
      images = ReadCocoAnnotations(source);
    } else {
      images = ReadViaAnnotations(source);
    }
  }
  if (images.empty()) throw FileError(source, "the dataset holds no images");
  return images;
}

}  // namespace jointdq

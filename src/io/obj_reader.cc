#include "io/obj_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <spdlog/spdlog.h>
#include <tiny_obj_loader.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/image_header.h"

namespace jointdq {
namespace {

std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

// A diffuse texture, loaded once, sampled with wrap-around (OBJ's default 'repeat').
class Texture {
 public:
  explicit Texture(cv::Mat bgr) : bgr_(std::move(bgr)) {}

  Rgb8 Sample(double u, double v) const {
    const int w = bgr_.cols, h = bgr_.rows;
    // A texture coordinate of nan or inf (found by fuzz/obj_fuzz) samples the corner texel.
    if (!std::isfinite(u)) u = 0;
    if (!std::isfinite(v)) v = 0;
    u -= std::floor(u);
    v -= std::floor(v);
    const double x = u * w - 0.5;
    const double y = (1.0 - v) * h - 0.5;  // OBJ's v goes up, image rows go down
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    double acc[3] = {0, 0, 0};
    for (int dy = 0; dy <= 1; ++dy) {
      for (int dx = 0; dx <= 1; ++dx) {
        const double wgt = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
        const int xi = ((x0 + dx) % w + w) % w;
        const int yi = ((y0 + dy) % h + h) % h;
        const cv::Vec3b& p = bgr_.at<cv::Vec3b>(yi, xi);
        for (int c = 0; c < 3; ++c) acc[c] += wgt * p[c];
      }
    }
    auto to_byte = [](double value) {
      return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 255.0)));
    };
    return {to_byte(acc[2]), to_byte(acc[1]), to_byte(acc[0])};
  }

 private:
  cv::Mat bgr_;
};

// tinyobjloader reads a malformed number as 0; check every 'v' line first so a corrupted
// coordinate (or NaN) is reported instead of silently moving a vertex.
void CheckVertexLines(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() < 2 || line[0] != 'v' || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream words(line.substr(2));
    std::string word;
    int count = 0;
    while (words >> word) {
      if (word[0] == '#') break;
      double value = 0.0;
      const char* end = word.data() + word.size();
      auto [ptr, ec] = std::from_chars(word.data() + (word[0] == '+' ? 1 : 0), end, value);
      if (ec != std::errc() || ptr != end || !std::isfinite(value)) {
        throw FileError(path, "line " + std::to_string(line_no) + ": vertex value '" + word +
                                  "' is not a finite number");
      }
      ++count;
    }
    if (count < 3) {
      throw FileError(path, "line " + std::to_string(line_no) + ": a vertex needs x y z");
    }
  }
}

}  // namespace

ColoredMesh ReadObj(const std::filesystem::path& path) {
  CheckVertexLines(path);
  const std::filesystem::path folder = path.parent_path();
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;   // fan-triangulated below, after the indices are checked
  config.vertex_color = false;  // no white fallback: a mesh without colours is an error
  config.mtl_search_path = folder.empty() ? "./" : folder.string() + "/";
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path.string(), config)) {
    const std::string why = FirstLine(reader.Error());
    throw FileError(path, "malformed OBJ: " + (why.empty() ? std::string("cannot parse") : why));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const auto& materials = reader.GetMaterials();
  const size_t num_positions = attrib.vertices.size() / 3;
  const size_t num_texcoords = attrib.texcoords.size() / 2;
  const bool has_vertex_colors =
      !attrib.colors.empty() && attrib.colors.size() == attrib.vertices.size();
  double color_scale = 255.0;
  for (tinyobj::real_t c : attrib.colors) {
    if (c > 1.0) color_scale = 1.0;
  }

  std::map<int, Texture> textures;  // by material id
  auto texture_for = [&](int material_id) -> const Texture* {
    if (material_id < 0 || material_id >= static_cast<int>(materials.size())) return nullptr;
    const std::string& name = materials[material_id].diffuse_texname;
    if (name.empty()) return nullptr;
    auto it = textures.find(material_id);
    if (it == textures.end()) {
      const std::filesystem::path texture_path = folder / name;
      CheckImageSize(texture_path);
      cv::Mat image =
          cv::imread(texture_path.string(), cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
      if (image.empty())
        throw FileError(texture_path, "cannot read the texture image of " + path.string());
      it = textures.emplace(material_id, Texture(std::move(image))).first;
    }
    return &it->second;
  };

  ColoredMesh mesh;
  // Output vertex for each (position index, texcoord index or -1) pair.
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of;
  auto output_vertex = [&](const tinyobj::index_t& idx, const Texture* texture, size_t face) {
    if (idx.vertex_index < 0 || static_cast<size_t>(idx.vertex_index) >= num_positions) {
      throw FileError(path, "face " + std::to_string(face) + " refers to vertex " +
                                std::to_string(idx.vertex_index + 1) + " but there are only " +
                                std::to_string(num_positions) + " vertices");
    }
    const bool textured = texture != nullptr;
    if (textured &&
        (idx.texcoord_index < 0 || static_cast<size_t>(idx.texcoord_index) >= num_texcoords)) {
      throw FileError(path, "face " + std::to_string(face) +
                                " uses a textured material but has no valid texture coordinate");
    }
    const std::uint64_t key = (static_cast<std::uint64_t>(idx.vertex_index) << 32) |
                              static_cast<std::uint32_t>(textured ? idx.texcoord_index : -1);
    auto [it, inserted] =
        vertex_of.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
    if (inserted) {
      const size_t v = static_cast<size_t>(idx.vertex_index);
      mesh.positions.emplace_back(attrib.vertices[3 * v], attrib.vertices[3 * v + 1],
                                  attrib.vertices[3 * v + 2]);
      if (textured) {
        const size_t t = static_cast<size_t>(idx.texcoord_index);
        mesh.colors.push_back(
            texture->Sample(attrib.texcoords[2 * t], attrib.texcoords[2 * t + 1]));
      } else if (has_vertex_colors) {
        auto to_byte = [&](tinyobj::real_t c) {
          return static_cast<std::uint8_t>(std::lround(std::clamp(c * color_scale, 0.0, 255.0)));
        };
        mesh.colors.push_back({to_byte(attrib.colors[3 * v]), to_byte(attrib.colors[3 * v + 1]),
                               to_byte(attrib.colors[3 * v + 2])});
      } else {
        throw FileError(
            path, "the mesh has no vertex colours and no texture for face " + std::to_string(face));
      }
    }
    return it->second;
  };

  size_t face_counter = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& m = shape.mesh;
    size_t offset = 0;
    for (size_t f = 0; f < m.num_face_vertices.size(); ++f, ++face_counter) {
      const size_t n = m.num_face_vertices[f];
      if (offset + n > m.indices.size())
        throw FileError(path, "malformed OBJ: face index list is short");
      const int material_id = f < m.material_ids.size() ? m.material_ids[f] : -1;
      const Texture* texture = texture_for(material_id);
      if (n >= 3) {
        const std::uint32_t first = output_vertex(m.indices[offset], texture, face_counter);
        for (size_t j = 1; j + 1 < n; ++j) {
          const std::uint32_t b = output_vertex(m.indices[offset + j], texture, face_counter);
          const std::uint32_t c = output_vertex(m.indices[offset + j + 1], texture, face_counter);
          mesh.triangles.push_back({first, b, c});
        }
      }
      offset += n;
    }
  }
  if (mesh.triangles.empty()) throw FileError(path, "the mesh has no faces");
  if (!reader.Warning().empty()) {
    spdlog::warn("{}: {}", path.string(), FirstLine(reader.Warning()));
  }
  return mesh;
}

}  // namespace jointdq

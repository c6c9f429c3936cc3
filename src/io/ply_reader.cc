#include "io/ply_reader.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "core/error.h"

namespace jointdq {
namespace {

enum class Format { kAscii, kBinaryLittle, kBinaryBig };
enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

size_t SizeOf(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
    case Scalar::kUint8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUint16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUint32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 1;
}

bool IsFloat(Scalar s) { return s == Scalar::kFloat32 || s == Scalar::kFloat64; }

std::optional<Scalar> ParseScalar(std::string_view name) {
  if (name == "char" || name == "int8") return Scalar::kInt8;
  if (name == "uchar" || name == "uint8") return Scalar::kUint8;
  if (name == "short" || name == "int16") return Scalar::kInt16;
  if (name == "ushort" || name == "uint16") return Scalar::kUint16;
  if (name == "int" || name == "int32") return Scalar::kInt32;
  if (name == "uint" || name == "uint32") return Scalar::kUint32;
  if (name == "float" || name == "float32") return Scalar::kFloat32;
  if (name == "double" || name == "float64") return Scalar::kFloat64;
  return std::nullopt;
}

struct Property {
  std::string name;
  Scalar type = Scalar::kFloat32;
  bool is_list = false;
  Scalar count_type = Scalar::kUint8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  size_t body_offset = 0;
};

// Thrown by the body cursor; the element loop adds which element failed.
struct BodyFailure {
  std::string problem;
};

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

Header ParseHeader(std::string_view bytes, const std::filesystem::path& source) {
  constexpr size_t kMaxHeaderBytes = 1 << 20;
  Header header;
  size_t pos = 0;
  size_t line_no = 0;
  bool have_format = false;
  auto next_line = [&]() -> std::optional<std::string_view> {
    if (pos >= bytes.size() || pos > kMaxHeaderBytes) return std::nullopt;
    size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) return std::nullopt;
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  auto fail = [&](const std::string& problem) -> InputError {
    return FileError(source,
                     "malformed PLY header, line " + std::to_string(line_no) + ": " + problem);
  };

  auto first = next_line();
  if (!first || SplitWords(*first) != std::vector<std::string_view>{"ply"}) {
    throw FileError(source, "not a PLY file (it does not start with 'ply')");
  }
  while (true) {
    auto line = next_line();
    if (!line) throw FileError(source, "malformed PLY header: no 'end_header' line");
    const auto words = SplitWords(*line);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") break;
    if (key == "format") {
      if (words.size() != 3) throw fail("expected 'format <type> 1.0'");
      if (words[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = Format::kBinaryLittle;
      } else if (words[1] == "binary_big_endian") {
        header.format = Format::kBinaryBig;
      } else {
        throw fail("unknown format '" + std::string(words[1]) + "'");
      }
      have_format = true;
    } else if (key == "element") {
      if (words.size() != 3) throw fail("expected 'element <name> <count>'");
      Element e;
      e.name = words[1];
      auto [ptr, ec] = std::from_chars(words[2].data(), words[2].data() + words[2].size(), e.count);
      if (ec != std::errc() || ptr != words[2].data() + words[2].size()) {
        throw fail("element count '" + std::string(words[2]) + "' is not a non-negative integer");
      }
      header.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (header.elements.empty()) throw fail("'property' before any 'element'");
      Property p;
      if (words.size() == 5 && words[1] == "list") {
        auto count_type = ParseScalar(words[2]);
        auto item_type = ParseScalar(words[3]);
        if (!count_type || !item_type) throw fail("unknown list property type");
        if (IsFloat(*count_type)) throw fail("a list count must have an integer type");
        p.is_list = true;
        p.count_type = *count_type;
        p.type = *item_type;
        p.name = words[4];
      } else if (words.size() == 3) {
        auto type = ParseScalar(words[1]);
        if (!type) throw fail("unknown property type '" + std::string(words[1]) + "'");
        p.type = *type;
        p.name = words[2];
      } else {
        throw fail("expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      header.elements.back().properties.push_back(std::move(p));
    } else {
      throw fail("unknown keyword '" + std::string(key) + "'");
    }
  }
  if (!have_format) throw FileError(source, "malformed PLY header: no 'format' line");
  header.body_offset = pos;
  return header;
}

// Reads scalars from the body in the file's format, bounds-checked.
class BodyCursor {
 public:
  BodyCursor(std::string_view body, Format format) : body_(body), format_(format) {}

  size_t remaining() const { return body_.size() - pos_; }

  double ReadScalar(Scalar type) {
    if (format_ == Format::kAscii) return ReadAscii(type);
    const size_t n = SizeOf(type);
    if (remaining() < n) throw BodyFailure{"the file ends early (truncated)"};
    unsigned char raw[8];
    std::memcpy(raw, body_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == Format::kBinaryBig) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(raw, raw + n);
    switch (type) {
      case Scalar::kInt8:
        return static_cast<double>(static_cast<std::int8_t>(raw[0]));
      case Scalar::kUint8:
        return static_cast<double>(raw[0]);
      case Scalar::kInt16:
        return static_cast<double>(Load<std::int16_t>(raw));
      case Scalar::kUint16:
        return static_cast<double>(Load<std::uint16_t>(raw));
      case Scalar::kInt32:
        return static_cast<double>(Load<std::int32_t>(raw));
      case Scalar::kUint32:
        return static_cast<double>(Load<std::uint32_t>(raw));
      case Scalar::kFloat32:
        return static_cast<double>(Load<float>(raw));
      case Scalar::kFloat64:
        return Load<double>(raw);
    }
    return 0.0;
  }

 private:
  template <typename T>
  static T Load(const unsigned char* raw) {
    T value;
    std::memcpy(&value, raw, sizeof(T));
    return value;
  }

  double ReadAscii(Scalar type) {
    while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
    if (pos_ >= body_.size()) throw BodyFailure{"the file ends early (truncated)"};
    size_t end = pos_;
    while (end < body_.size() && !std::isspace(static_cast<unsigned char>(body_[end]))) ++end;
    const char* first = body_.data() + pos_;
    const char* last = body_.data() + end;
    double value = 0.0;
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) {
      value = (*first == '-') ? -std::numeric_limits<double>::infinity()
                              : std::numeric_limits<double>::infinity();
    } else if (ec != std::errc() || ptr != last) {
      std::string token(first, std::min<size_t>(last - first, 20));
      throw BodyFailure{"expected a number but found '" + token + "'"};
    }
    if (!IsFloat(type) && std::isfinite(value) && value != std::floor(value)) {
      throw BodyFailure{"expected an integer but found '" + std::string(first, last) + "'"};
    }
    pos_ = end;
    return value;
  }

  std::string_view body_;
  Format format_;
  size_t pos_ = 0;
};

enum class Role { kSkip, kX, kY, kZ, kRed, kGreen, kBlue, kDamage, kFaceIndices };

Role VertexRole(const Property& p) {
  if (p.is_list) return Role::kSkip;
  const std::string& n = p.name;
  if (n == "x") return Role::kX;
  if (n == "y") return Role::kY;
  if (n == "z") return Role::kZ;
  if (n == "red" || n == "r" || n == "diffuse_red") return Role::kRed;
  if (n == "green" || n == "g" || n == "diffuse_green") return Role::kGreen;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return Role::kBlue;
  if (n == "damage") return Role::kDamage;
  return Role::kSkip;
}

// Smallest number of body bytes one instance of `e` can take, to reject absurd counts early.
size_t MinInstanceBytes(const Element& e, Format format) {
  size_t n = 0;
  for (const Property& p : e.properties) {
    if (format == Format::kAscii) {
      n += 2;  // one digit and a separator
    } else {
      n += p.is_list ? SizeOf(p.count_type) : SizeOf(p.type);
    }
  }
  return n;
}

std::uint8_t ToByte(double v) {
  if (!(v > 0.0)) return 0;  // also maps NaN to 0
  if (v >= 255.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v));
}

// The vertex and face elements (the first of each name), checked to be usable.
struct MeshElements {
  const Element* vertex = nullptr;
  const Element* face = nullptr;
};

MeshElements FindMeshElements(const Header& header, const std::filesystem::path& source) {
  MeshElements m;
  for (const Element& e : header.elements) {
    if (e.name == "vertex" && !m.vertex) m.vertex = &e;
    if (e.name == "face" && !m.face) m.face = &e;
  }
  if (!m.vertex) throw FileError(source, "the PLY file has no 'vertex' element");
  if (!m.face) throw FileError(source, "the mesh has no faces (no 'face' element)");
  if (m.vertex->count > std::numeric_limits<std::uint32_t>::max()) {
    throw FileError(source, "too many vertices (" + std::to_string(m.vertex->count) + ")");
  }
  return m;
}

// Which vertex properties are present, and how the colours convert to 0-255.
struct VertexLayout {
  bool has_damage = false;
  bool float_colors = false;  // converted once their range is known (see FinishFloatColors)
  double color_scale = 1.0;   // integer colours: multiplies the stored value into 0-255
};

VertexLayout InspectVertexProperties(const Element& vertex, const std::filesystem::path& source) {
  bool has_xyz[3] = {false, false, false};
  int color_channels = 0;
  std::optional<Scalar> color_type;
  VertexLayout layout;
  for (const Property& p : vertex.properties) {
    const Role r = VertexRole(p);
    if (r == Role::kX || r == Role::kY || r == Role::kZ) {
      has_xyz[static_cast<int>(r) - static_cast<int>(Role::kX)] = true;
    }
    if (r == Role::kRed || r == Role::kGreen || r == Role::kBlue) {
      ++color_channels;
      color_type = p.type;
    }
    if (r == Role::kDamage) layout.has_damage = true;
  }
  if (!has_xyz[0] || !has_xyz[1] || !has_xyz[2]) {
    throw FileError(source, "the vertex element lacks one of the x, y, z properties");
  }
  if (color_channels != 3) {
    throw FileError(source, "the mesh has no vertex colours (red, green, blue)");
  }
  layout.float_colors = IsFloat(*color_type);
  layout.color_scale =
      (*color_type == Scalar::kUint16 || *color_type == Scalar::kInt16) ? 255.0 / 65535.0 : 1.0;
  return layout;
}

// The mesh as the body's elements fill it in, element by element.
class MeshBuilder {
 public:
  MeshBuilder(const MeshElements& elements, const VertexLayout& layout,
              const std::filesystem::path& source)
      : elements_(elements), layout_(layout), source_(source) {}

  // Reads every instance of `e` (any element: those that are not the mesh's are skipped).
  void ReadElement(const Element& e, Format format, BodyCursor& cursor) {
    // An element without properties takes no bytes: nothing to read, however many it declares
    // (found by fuzz/ply_fuzz: 2^64 of them spun here, and a face element so declared reserved
    // that many triangles).
    if (e.properties.empty()) return;
    const size_t min_bytes = MinInstanceBytes(e, format);
    if (min_bytes > 0 && e.count > cursor.remaining() / min_bytes) {
      throw FileError(source_, "truncated or malformed: the header declares " +
                                   std::to_string(e.count) + " " + e.name +
                                   " entries but the file is too short to hold them");
    }
    const std::vector<Role> roles = RolesOf(e);
    Reserve(e);
    size_t dropped_faces = 0;
    for (std::uint64_t i = 0; i < e.count; ++i) {
      try {
        for (size_t k = 0; k < e.properties.size(); ++k) {
          const Property& p = e.properties[k];
          if (p.is_list) {
            if (!ReadList(p, roles[k], cursor)) ++dropped_faces;
          } else {
            StoreScalar(i, roles[k], cursor.ReadScalar(p.type));
          }
        }
      } catch (const BodyFailure& failure) {
        throw FileError(source_, "in " + e.name + " " + std::to_string(i) + " of " +
                                     std::to_string(e.count) + ": " + failure.problem);
      }
    }
    if (dropped_faces > 0) {
      spdlog::warn("{}: dropped {} faces with fewer than three vertices", source_.string(),
                   dropped_faces);
    }
  }

  // Float colours in [0, 1] scale to 0-255; if any exceeds 1 they are taken as 0-255 already.
  ColoredMesh Finish() {
    if (layout_.float_colors) {
      const double scale = float_colors_exceed_one_ ? 1.0 : 255.0;
      for (size_t i = 0; i < mesh_.colors.size(); ++i) {
        mesh_.colors[i] = {ToByte(raw_colors_[i * 3] * scale),
                           ToByte(raw_colors_[i * 3 + 1] * scale),
                           ToByte(raw_colors_[i * 3 + 2] * scale)};
      }
    }
    return std::move(mesh_);
  }

 private:
  std::vector<Role> RolesOf(const Element& e) const {
    const bool is_vertex = (&e == elements_.vertex);
    const bool is_face = (&e == elements_.face);
    std::vector<Role> roles;
    for (const Property& p : e.properties) {
      Role r = Role::kSkip;
      if (is_vertex) r = VertexRole(p);
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        r = Role::kFaceIndices;
      }
      roles.push_back(r);
    }
    if (is_face && std::find(roles.begin(), roles.end(), Role::kFaceIndices) == roles.end()) {
      throw FileError(source_, "the face element has no 'vertex_indices' list");
    }
    return roles;
  }

  void Reserve(const Element& e) {
    if (&e == elements_.vertex) {
      mesh_.positions.resize(e.count, Eigen::Vector3d::Zero());
      mesh_.colors.resize(e.count);
      if (layout_.has_damage) mesh_.damage.resize(e.count, 0.0f);
      if (layout_.float_colors) raw_colors_.resize(e.count * 3);
    }
    if (&e == elements_.face) mesh_.triangles.reserve(e.count);
  }

  // Reads one list; a face's vertex indices are fan-triangulated into the mesh. False when the
  // list was a face with fewer than three vertices (dropped).
  bool ReadList(const Property& p, Role role, BodyCursor& cursor) {
    const double count_d = cursor.ReadScalar(p.count_type);
    if (count_d < 0 || count_d > 1e6) {
      throw BodyFailure{"invalid list length " + std::to_string(count_d)};
    }
    const auto count = static_cast<size_t>(count_d);
    const bool is_face = role == Role::kFaceIndices;
    if (is_face) polygon_.clear();
    const std::uint64_t num_vertices = elements_.vertex->count;
    for (size_t j = 0; j < count; ++j) {
      const double v = cursor.ReadScalar(p.type);
      if (!is_face) continue;
      if (!(v >= 0.0) || v >= static_cast<double>(num_vertices)) {
        throw BodyFailure{"vertex index " + std::to_string(static_cast<long long>(v)) +
                          " is out of range (the mesh has " + std::to_string(num_vertices) +
                          " vertices)"};
      }
      polygon_.push_back(static_cast<std::uint32_t>(v));
    }
    if (!is_face) return true;
    if (polygon_.size() < 3) return false;
    for (size_t j = 1; j + 1 < polygon_.size(); ++j) {
      mesh_.triangles.push_back({polygon_[0], polygon_[j], polygon_[j + 1]});
    }
    return true;
  }

  // Stores scalar property `v` of vertex i by its role (other elements' scalars are kSkip).
  void StoreScalar(std::uint64_t i, Role role, double v) {
    switch (role) {
      case Role::kX:
        mesh_.positions[i].x() = v;
        break;
      case Role::kY:
        mesh_.positions[i].y() = v;
        break;
      case Role::kZ:
        mesh_.positions[i].z() = v;
        break;
      case Role::kRed:
      case Role::kGreen:
      case Role::kBlue: {
        const int c = static_cast<int>(role) - static_cast<int>(Role::kRed);
        if (layout_.float_colors) {
          raw_colors_[i * 3 + c] = static_cast<float>(v);
          if (v > 1.0) float_colors_exceed_one_ = true;
        } else {
          const std::uint8_t byte = ToByte(v * layout_.color_scale);
          if (c == 0) mesh_.colors[i].r = byte;
          if (c == 1) mesh_.colors[i].g = byte;
          if (c == 2) mesh_.colors[i].b = byte;
        }
        break;
      }
      case Role::kDamage:
        mesh_.damage[i] = static_cast<float>(std::clamp(v, 0.0, 1.0));
        break;
      default:
        break;
    }
  }

  const MeshElements elements_;
  const VertexLayout layout_;
  const std::filesystem::path& source_;
  ColoredMesh mesh_;
  std::vector<float> raw_colors_;  // only for float colours, converted in Finish()
  bool float_colors_exceed_one_ = false;
  std::vector<std::uint32_t> polygon_;  // the face being read
};

}  // namespace

ColoredMesh ParsePly(std::string_view bytes, const std::filesystem::path& source) {
  const Header header = ParseHeader(bytes, source);
  BodyCursor cursor(bytes.substr(header.body_offset), header.format);
  const MeshElements elements = FindMeshElements(header, source);
  MeshBuilder builder(elements, InspectVertexProperties(*elements.vertex, source), source);
  for (const Element& e : header.elements) builder.ReadElement(e, header.format, cursor);
  return builder.Finish();
}

ColoredMesh ReadPly(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw FileError(path, "cannot read the file size");
  in.seekg(0, std::ios::beg);
  std::string bytes(static_cast<size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size)) throw FileError(path, "read error");
  if (bytes.empty()) throw FileError(path, "the file is empty");
  return ParsePly(bytes, path);
}

}  // namespace jointdq

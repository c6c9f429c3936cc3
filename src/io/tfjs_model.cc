#include "io/tfjs_model.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/bounded_json.h"
#include "core/error.h"

namespace jointdq {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Model topologies are a few MB; shards of the models jointdq imports are tens of MB. Anything
// far larger is not a model this reader should allocate for.
constexpr std::uintmax_t kMaxFileBytes = 1ULL << 30;
constexpr std::uint64_t kMaxTensorElements = 1ULL << 28;

std::string ReadWholeFile(const fs::path& path, const char* what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw FileError(path, std::string("no such ") + what);
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw FileError(path, std::string("cannot read the ") + what);
  if (size > kMaxFileBytes) {
    throw FileError(path, std::string("the ") + what + " is " + std::to_string(size) +
                              " bytes, more than the 1 GiB a model file may have");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, std::string("cannot open the ") + what);
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) {
    throw FileError(path, std::string("cannot read the whole ") + what);
  }
  return text;
}

bool IsIdentStart(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == '$';
}
bool IsIdentChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '$';
}

// Copies a double-quoted JavaScript string at js[i] to `out` as a JSON string; returns the index
// after it. JSON and JavaScript agree on the escapes a minifier emits, except \x.. and \', which
// are rewritten.
size_t CopyString(std::string_view js, size_t i, std::string& out, const fs::path& source) {
  const char quote = js[i];
  out += '"';
  for (++i; i < js.size(); ++i) {
    const char c = js[i];
    if (c == quote) {
      out += '"';
      return i + 1;
    }
    if (c == '"') {
      out += "\\\"";
    } else if (c == '\\') {
      if (i + 1 >= js.size()) break;
      const char e = js[++i];
      if (e == '\'') {
        out += '\'';
      } else if (e == 'x') {
        if (i + 2 >= js.size() || !std::isxdigit(static_cast<unsigned char>(js[i + 1])) ||
            !std::isxdigit(static_cast<unsigned char>(js[i + 2]))) {
          throw FileError(source, "bad \\x escape in a string");
        }
        out += "\\u00";
        out += js[i + 1];
        out += js[i + 2];
        i += 2;
      } else {
        out += '\\';
        out += e;
      }
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned char>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  throw FileError(source, "a string is not closed");
}

// Skips spaces and comments.
size_t SkipSpace(std::string_view js, size_t i) {
  while (i < js.size()) {
    if (std::isspace(static_cast<unsigned char>(js[i]))) {
      ++i;
    } else if (js.compare(i, 2, "//") == 0) {
      while (i < js.size() && js[i] != '\n') ++i;
    } else if (js.compare(i, 2, "/*") == 0) {
      const size_t end = js.find("*/", i + 2);
      i = end == std::string_view::npos ? js.size() : end + 2;
    } else {
      break;
    }
  }
  return i;
}

// The index of the first `exports=` followed by `open` (skipping spaces), or npos.
size_t FindExport(std::string_view js, char open) {
  for (size_t at = js.find("exports"); at != std::string_view::npos;
       at = js.find("exports", at + 1)) {
    size_t i = SkipSpace(js, at + 7);
    if (i >= js.size() || js[i] != '=') continue;
    i = SkipSpace(js, i + 1);
    if (i < js.size() && js[i] == open) return i;
  }
  return std::string_view::npos;
}

// TF.js dtype of a manifest entry's stored values -> bytes per element.
int StoredBytes(const json& entry, const fs::path& source, std::string& stored) {
  const std::string dtype = entry.at("dtype").get<std::string>();
  if (entry.contains("quantization")) {
    stored = entry.at("quantization").at("dtype").get<std::string>();
    if (dtype != "float32" && dtype != "int32") {
      throw FileError(source, "weight '" + entry.at("name").get<std::string>() +
                                  "': quantised dtype '" + dtype + "' is not supported");
    }
    if (stored == "uint8") return 1;
    if (stored == "uint16" || stored == "float16") return 2;
    throw FileError(source, "weight '" + entry.at("name").get<std::string>() +
                                "': unknown quantisation dtype '" + stored + "'");
  }
  stored = dtype;
  if (dtype == "float32" || dtype == "int32") return 4;
  if (dtype == "bool") return 1;
  throw FileError(source, "weight '" + entry.at("name").get<std::string>() +
                              "': unsupported dtype '" + dtype + "'");
}

// The shard file for manifest path `name` beside the topology file.
fs::path ShardFile(const fs::path& dir, const std::string& name, const fs::path& source) {
  if (name.empty() || name.find("..") != std::string::npos || name.front() == '/') {
    throw FileError(source, "shard path '" + name + "' leaves the model's folder");
  }
  std::error_code ec;
  for (const char* suffix : {"", ".bin", ".min.js", ".js"}) {
    const fs::path p = dir / (name + suffix);
    if (fs::is_regular_file(p, ec)) return p;
  }
  throw FileError(dir / name, "missing weights shard (looked for it, .bin and .min.js)");
}

std::vector<std::uint8_t> ReadShard(const fs::path& path) {
  const std::string bytes = ReadWholeFile(path, "weights shard");
  const std::string ext = path.extension().string();
  if (ext != ".js") return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
  const size_t open = FindExport(bytes, '"');
  if (open == std::string::npos) {
    throw FileError(path, "not a TF.js weights module (no exported base64 string)");
  }
  const size_t close = bytes.find('"', open + 1);
  if (close == std::string::npos)
    throw FileError(path, "truncated: the base64 string is not closed");
  return DecodeBase64(std::string_view(bytes).substr(open + 1, close - open - 1), path);
}

float Dequantised(const std::uint8_t* p, const std::string& stored, double scale, double min) {
  if (stored == "uint8") return static_cast<float>(p[0] * scale + min);
  std::uint16_t h;
  std::memcpy(&h, p, 2);  // little-endian, as TF.js writes it
  if (stored == "uint16") return static_cast<float>(h * scale + min);
  return HalfToFloat(h);  // float16
}

}  // namespace

const TfjsTensor* TfjsModel::Find(std::string_view name) const {
  for (const TfjsTensor& t : weights) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

const TfjsTensor& TfjsModel::At(std::string_view name) const {
  const TfjsTensor* t = Find(name);
  if (t == nullptr) throw FileError(topology_file, "no weight named '" + std::string(name) + "'");
  return *t;
}

float HalfToFloat(std::uint16_t h) {
  const int sign = (h >> 15) & 1;
  const int exponent = (h >> 10) & 0x1f;
  const int mantissa = h & 0x3ff;
  float v;
  if (exponent == 0) {
    v = std::ldexp(static_cast<float>(mantissa), -24);
  } else if (exponent == 31) {
    v = mantissa == 0 ? std::numeric_limits<float>::infinity()
                      : std::numeric_limits<float>::quiet_NaN();
  } else {
    v = std::ldexp(static_cast<float>(mantissa + 1024), exponent - 25);
  }
  return sign ? -v : v;
}

std::vector<std::uint8_t> DecodeBase64(std::string_view text, const fs::path& source) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3 + 3);
  std::uint32_t acc = 0;
  int bits = 0;
  size_t i = 0;
  for (; i < text.size() && text[i] != '='; ++i) {
    const int v = value(text[i]);
    if (v < 0) {
      throw FileError(source, "not base64: character " + std::to_string(i + 1) + " is '" +
                                  std::string(1, text[i]) + "'");
    }
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xff));
    }
  }
  for (; i < text.size(); ++i) {
    if (text[i] != '=') throw FileError(source, "not base64: data after the padding");
  }
  return out;
}

std::string ExportedObjectLiteralToJson(std::string_view js, const fs::path& source) {
  const size_t start = FindExport(js, '{');
  if (start == std::string_view::npos) {
    throw FileError(source, "not a TF.js model module (no exported object literal)");
  }
  std::string out;
  out.reserve(js.size() - start);
  int depth = 0;
  size_t i = start;
  while (i < js.size()) {
    i = SkipSpace(js, i);
    if (i >= js.size()) break;
    const char c = js[i];
    if (c == '{' || c == '[') {
      if (++depth > 256) throw FileError(source, "the model's JSON is nested over 256 deep");
      out += c;
      ++i;
    } else if (c == '}' || c == ']') {
      out += c;
      ++i;
      if (--depth == 0) return out;
    } else if (c == ':' || c == ',') {
      out += c;
      ++i;
    } else if (c == '"' || c == '\'') {
      i = CopyString(js, i, out, source);
    } else if (c == '!' && i + 1 < js.size() && (js[i + 1] == '0' || js[i + 1] == '1')) {
      out += js[i + 1] == '0' ? "true" : "false";
      i += 2;
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+') {
      const char* begin = js.data() + i;
      char* end = nullptr;
      // The literal is copied so strtod stops at its end even when the file is not terminated.
      size_t n = 0;
      while (i + n < js.size() && (std::isalnum(static_cast<unsigned char>(js[i + n])) ||
                                   js[i + n] == '.' || js[i + n] == '-' || js[i + n] == '+')) {
        ++n;
      }
      const std::string literal(begin, n);
      const double v = std::strtod(literal.c_str(), &end);
      if (n == 0 || end != literal.c_str() + literal.size() || !std::isfinite(v)) {
        throw FileError(source, "bad number '" + literal + "' in the model");
      }
      char buf[40];
      if (v == std::floor(v) && std::fabs(v) < 1e15 &&
          literal.find_first_of(".eE") == literal.npos) {
        std::snprintf(buf, sizeof(buf), "%.0f", v);
      } else {
        std::snprintf(buf, sizeof(buf), "%.17g", v);
      }
      out += buf;
      i += n;
    } else if (IsIdentStart(c)) {
      size_t n = 1;
      while (i + n < js.size() && IsIdentChar(js[i + n])) ++n;
      const std::string word(js.substr(i, n));
      const size_t after = SkipSpace(js, i + n);
      if (after < js.size() && js[after] == ':') {
        out += '"' + word + '"';
      } else if (word == "true" || word == "false" || word == "null") {
        out += word;
      } else if (word == "void") {
        const size_t zero = SkipSpace(js, after);
        if (zero >= js.size() || js[zero] != '0')
          throw FileError(source, "bad 'void' in the model");
        out += "null";
        n = zero + 1 - i;
      } else {
        throw FileError(source,
                        "the model's object literal holds code ('" + word + "'), not only data");
      }
      i += n;
    } else {
      throw FileError(source, std::string("unexpected character '") + c + "' in the model");
    }
  }
  throw FileError(source, "truncated: the model's object literal is not closed");
}

TfjsModel ReadTfjsModel(const fs::path& path) {
  std::error_code ec;
  fs::path topology_file = path;
  if (fs::is_directory(path, ec)) {
    topology_file = path / "model.json";
    if (!fs::is_regular_file(topology_file, ec)) topology_file = path / "model.min.js";
    if (!fs::is_regular_file(topology_file, ec)) {
      throw FileError(path, "not a TF.js model folder (no model.json or model.min.js)");
    }
  }
  TfjsModel model;
  model.topology_file = topology_file;
  const std::string text = ReadWholeFile(topology_file, "TF.js model file");
  BoundedJson parsed = ParseBoundedJson(
      topology_file.extension() == ".js" ? ExportedObjectLiteralToJson(text, topology_file) : text);
  if (!parsed.ok()) throw FileError(topology_file, "malformed model JSON (" + parsed.error + ")");
  json j = std::move(parsed.value);
  try {
    if (!j.is_object() || !j.contains("modelTopology") || !j.contains("weightsManifest")) {
      throw FileError(topology_file, "not a TF.js model (no modelTopology and weightsManifest)");
    }
    model.topology = j.at("modelTopology");
    if (j.contains("format")) {
      model.format = j.at("format").get<std::string>();
    } else {
      model.format = model.topology.contains("node") ? "graph-model" : "layers-model";
    }
    if (model.format != "layers-model" && model.format != "graph-model") {
      throw FileError(topology_file, "unknown TF.js format '" + model.format + "'");
    }
    const fs::path dir = topology_file.parent_path();
    for (const json& group : j.at("weightsManifest")) {
      std::vector<std::uint8_t> bytes;
      fs::path last_shard;
      for (const json& p : group.at("paths")) {
        last_shard = ShardFile(dir, p.get<std::string>(), topology_file);
        const std::vector<std::uint8_t> shard = ReadShard(last_shard);
        if (bytes.size() + shard.size() > kMaxFileBytes) {
          throw FileError(last_shard, "the weights exceed 1 GiB");
        }
        bytes.insert(bytes.end(), shard.begin(), shard.end());
      }
      if (last_shard.empty()) throw FileError(topology_file, "a weights group names no shard");
      size_t offset = 0;
      for (const json& entry : group.at("weights")) {
        TfjsTensor t;
        t.name = entry.at("name").get<std::string>();
        std::uint64_t count = 1;
        for (const json& d : entry.at("shape")) {
          const std::int64_t v = JsonInteger<std::int64_t>(d);  // 2^70 is a float: checked
          if (v < 0) throw FileError(topology_file, "weight '" + t.name + "' has a negative size");
          t.shape.push_back(v);
          if (v > 0 && count > kMaxTensorElements / static_cast<std::uint64_t>(v)) {
            throw FileError(topology_file, "weight '" + t.name + "' is too large");
          }
          count *= static_cast<std::uint64_t>(v);
          if (count > kMaxTensorElements) {
            throw FileError(topology_file, "weight '" + t.name + "' is too large");
          }
        }
        std::string stored;
        const int width = StoredBytes(entry, topology_file, stored);
        const std::uint64_t need = count * static_cast<std::uint64_t>(width);
        if (offset + need > bytes.size()) {
          throw FileError(last_shard, "truncated: the manifest needs more than the shards' " +
                                          std::to_string(bytes.size()) + " bytes (at weight '" +
                                          t.name + "')");
        }
        const std::uint8_t* p = bytes.data() + offset;
        t.values.resize(static_cast<size_t>(count));
        if (entry.contains("quantization")) {
          const json& q = entry.at("quantization");
          const double scale = stored == "float16" ? 0.0 : q.at("scale").get<double>();
          const double min = stored == "float16" ? 0.0 : q.at("min").get<double>();
          for (size_t k = 0; k < t.values.size(); ++k) {
            t.values[k] = Dequantised(p + k * width, stored, scale, min);
          }
        } else if (stored == "float32") {
          // (need == 0 for an empty tensor, whose data pointers may be null: found by
          // fuzz/tfjs_model_fuzz.)
          if (need > 0) std::memcpy(t.values.data(), p, static_cast<size_t>(need));
        } else if (stored == "int32") {
          for (size_t k = 0; k < t.values.size(); ++k) {
            std::int32_t v;
            std::memcpy(&v, p + k * 4, 4);
            t.values[k] = static_cast<float>(v);
          }
        } else {  // bool
          for (size_t k = 0; k < t.values.size(); ++k) t.values[k] = p[k] ? 1.0f : 0.0f;
        }
        offset += static_cast<size_t>(need);
        model.weights.push_back(std::move(t));
      }
      if (offset != bytes.size()) {
        throw FileError(last_shard, "the shards hold " + std::to_string(bytes.size()) +
                                        " bytes but the manifest describes " +
                                        std::to_string(offset));
      }
      model.weight_bytes += bytes.size();
    }
  } catch (const json::exception& e) {
    throw FileError(topology_file, std::string("malformed TF.js manifest: ") + e.what());
  }
  return model;
}

}  // namespace jointdq

// Batch manifests for `jointdq run --manifest joints.csv`.
#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "pipeline/inspect.h"
#include "reconstruct/marker_sizes.h"

namespace fs = std::filesystem;

namespace jointdq::pipeline {
namespace {

// One CSV record: comma-separated, fields may be "quoted" with "" for a quote.
std::vector<std::string> SplitCsv(const std::string& line, const fs::path& csv, int number) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"' && fields.back().empty()) {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (quoted) throw FileError(csv, fmt::format("line {}: unterminated quote", number));
  for (std::string& f : fields) {
    const size_t a = f.find_first_not_of(" \t");
    const size_t b = f.find_last_not_of(" \t");
    f = a == std::string::npos ? "" : f.substr(a, b - a + 1);
  }
  return fields;
}

double ParseNumber(const std::string& text, const std::string& column, const fs::path& csv,
                   int number) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw FileError(csv,
                  fmt::format("line {}: column {}: '{}' is not a number", number, column, text));
}

// One joint's line: its fields override `options`. Throws InputError naming the file and line.
void ParseRow(const std::string& line, const std::vector<std::string>& header, const fs::path& csv,
              int number, const std::function<fs::path(const std::string&)>& resolve,
              InspectOptions& options) {
  const std::vector<std::string> fields = SplitCsv(line, csv, number);
  if (fields.size() != header.size()) {
    throw FileError(csv, fmt::format("line {}: {} fields, the header has {}", number, fields.size(),
                                     header.size()));
  }
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& h = header[c];
    const std::string& v = fields[c];
    if (v.empty()) continue;
    if (h == "input") {
      options.input = resolve(v);
    } else if (h == "report_dir" || h == "out") {
      options.report_dir = resolve(v);
    } else if (h == "joint_id") {
      options.joint_id = v;
    } else if (h == "site") {
      options.site = v;
    } else if (h == "date") {
      options.date = v;
    } else if (h == "marker_mm") {
      options.marker_mm = ParseNumber(v, h, csv, number);
      options.assume_length_mm = 0;
    } else if (h == "marker_sizes") {
      std::vector<std::string> sizes;
      std::string one;
      for (std::istringstream words(v); words >> one;) sizes.push_back(one);
      options.marker_mm_by_id = reconstruct::ParseMarkerSizes(
          sizes, fmt::format("line {}: column marker_sizes:", number));
      options.assume_length_mm = 0;
    } else if (h == "assume_length_mm") {
      options.assume_length_mm = ParseNumber(v, h, csv, number);
      options.marker_mm = 0;
    } else if (h == "intrinsics") {
      options.intrinsics = resolve(v);
    } else if (h == "threshold") {
      const double t = ParseNumber(v, h, csv, number);
      if (!(t >= 0 && t <= 255) || t != std::floor(t)) {
        throw FileError(csv, fmt::format("line {}: column threshold: '{}' is not a whole number "
                                         "from 0 to 255",
                                         number, v));
      }
      options.threshold = static_cast<int>(t);
    } else if (h == "mode") {
      try {
        options.mode = ParseJdiMode(v);
      } catch (const InputError& e) {
        throw FileError(csv, fmt::format("line {}: {}", number, e.what()));
      }
    }
  }
  if (options.input.empty() || options.report_dir.empty()) {
    throw FileError(csv, fmt::format("line {}: input and report_dir must not be empty", number));
  }
}

}  // namespace

std::vector<ManifestRow> ReadManifest(const fs::path& csv, const InspectOptions& defaults) {
  std::error_code ec;
  if (!fs::is_regular_file(csv, ec)) throw FileError(csv, "no such manifest file");
  std::ifstream in(csv);
  if (!in) throw FileError(csv, "cannot be read");
  const fs::path base = csv.has_parent_path() ? csv.parent_path() : fs::path(".");
  const auto resolve = [&](const std::string& p) {
    return fs::path(p).is_absolute() ? fs::path(p) : base / p;
  };

  static const std::set<std::string> kKnown = {
      "input",        "report_dir",       "out",        "joint_id",  "site", "date", "marker_mm",
      "marker_sizes", "assume_length_mm", "intrinsics", "threshold", "mode"};
  std::string line;
  int number = 0;
  std::vector<std::string> header;
  std::vector<ManifestRow> rows;
  std::set<std::string> report_dirs;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t,") == std::string::npos || line[0] == '#') continue;
    if (header.empty()) {
      header = SplitCsv(line, csv, number);
      std::set<std::string> seen;
      for (const std::string& h : header) {
        if (!kKnown.count(h)) {
          throw FileError(csv, fmt::format("line {}: unknown column '{}' (known: input, "
                                           "report_dir, joint_id, site, date, marker_mm, "
                                           "marker_sizes, assume_length_mm, intrinsics, "
                                           "threshold, mode)",
                                           number, h));
        }
        if (!seen.insert(h).second) {
          throw FileError(csv, fmt::format("line {}: column '{}' appears twice", number, h));
        }
      }
      if (!seen.count("input") || !(seen.count("report_dir") || seen.count("out"))) {
        throw FileError(csv, fmt::format("line {}: the header needs the columns input and "
                                         "report_dir",
                                         number));
      }
      continue;
    }
    ManifestRow row;
    row.line = number;
    row.options = defaults;
    try {
      ParseRow(line, header, csv, number, resolve, row.options);
      const std::string key = fs::absolute(row.options.report_dir).lexically_normal().string();
      if (!report_dirs.insert(key).second) {
        throw FileError(csv, fmt::format("line {}: report_dir {} is used by an earlier line",
                                         number, row.options.report_dir.string()));
      }
    } catch (const InputError& e) {
      row.error = e.what();
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw FileError(csv, "lists no joints (a header line and one line per joint)");
  return rows;
}

}  // namespace jointdq::pipeline

// JSON parsing with a bound on nesting. nlohmann::json parses any depth, but copying, dumping or
// destroying a value recurses once per level, so a file nested 10^5 deep (a few hundred kB)
// overflows the stack later, far from the reader. Every JSON file jointdq reads goes through
// ParseBoundedJson (docs/reliability.md, "Resource limits").
#pragma once

#include <istream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace jointdq {

// Deeper than any file jointdq writes or reads (TF.js model topologies nest about 10 levels).
inline constexpr int kMaxJsonDepth = 64;

struct BoundedJson {
  nlohmann::json value;  // discarded (is_discarded()) when `error` is set
  std::string error;     // empty, or why the text is refused: malformed, or nested too deep
  [[nodiscard]] bool ok() const { return error.empty(); }
};

// Parses `text` as JSON nested at most kMaxJsonDepth levels deep. Never throws for bad text.
[[nodiscard]] BoundedJson ParseBoundedJson(std::string_view text);
[[nodiscard]] BoundedJson ParseBoundedJson(std::istream& in);

}  // namespace jointdq

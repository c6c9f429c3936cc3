// JSON parsing with a bound on nesting. nlohmann::json parses any depth, but copying, dumping or
// destroying a value recurses once per level, so a file nested 10^5 deep (a few hundred kB)
// overflows the stack later, far from the reader. Every JSON file jointdq reads goes through
// ParseBoundedJson (docs/reliability.md, "Resource limits").
#pragma once

#include <cstdint>
#include <istream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>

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

// `j` as an integer type T. Throws nlohmann::json::type_error (a malformed file to every reader)
// when `j` is not an integer number or does not fit T: nlohmann's get<int>() converts a float
// such as 1e74 with undefined behaviour (found by fuzz/model_info_fuzz).
template <typename T = int>
[[nodiscard]] T JsonInteger(const nlohmann::json& j) {
  const auto fail = [&](const char* why) {
    return nlohmann::json::type_error::create(302, std::string(why), &j);
  };
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
      throw fail("integer out of range");
    }
    return static_cast<T>(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    if constexpr (std::is_unsigned_v<T>) {
      if (v < 0) throw fail("integer out of range");
      if (static_cast<std::uint64_t>(v) > std::numeric_limits<T>::max()) {
        throw fail("integer out of range");
      }
    } else {
      if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
        throw fail("integer out of range");
      }
    }
    return static_cast<T>(v);
  }
  throw fail(j.is_number() ? "expected a whole number" : "expected a number");
}

// The integer at `key` of object `j`, or `fallback` when the key is absent.
template <typename T = int>
[[nodiscard]] T JsonInteger(const nlohmann::json& j, const char* key, T fallback) {
  const auto it = j.find(key);
  return it == j.end() ? fallback : JsonInteger<T>(*it);
}

// The string at `key` of `j`, or `fallback` when `j` is no object, the key is absent or its value
// is no string (format checks: {"format": 5} is simply not the expected file).
[[nodiscard]] inline std::string JsonStringOr(const nlohmann::json& j, const char* key,
                                              const std::string& fallback) {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}

}  // namespace jointdq

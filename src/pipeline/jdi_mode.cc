// The names of the JDI modes (--mode, a manifest's mode column).
#include <map>
#include <string>

#include "core/error.h"
#include "pipeline/inspect.h"

namespace jointdq::pipeline {

const char* JdiModeName(JdiMode mode) {
  return mode == JdiMode::kProbability ? "probability" : "red";
}

std::map<std::string, JdiMode> JdiModesByName() {
  return {{JdiModeName(JdiMode::kRed), JdiMode::kRed},
          {JdiModeName(JdiMode::kProbability), JdiMode::kProbability}};
}

JdiMode ParseJdiMode(const std::string& name) {
  const auto modes = JdiModesByName();
  if (const auto it = modes.find(name); it != modes.end()) return it->second;
  throw InputError("--mode must be 'red' or 'probability' (got '" + name + "')");
}

}  // namespace jointdq::pipeline

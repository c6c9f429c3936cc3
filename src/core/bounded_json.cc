#include "core/bounded_json.h"

#include <iterator>

namespace jointdq {
namespace {

struct TooDeep {};

template <typename Input>
BoundedJson Parse(Input&& input) {
  BoundedJson out;
  const nlohmann::json::parser_callback_t bound = [](int depth, nlohmann::json::parse_event_t,
                                                     nlohmann::json&) {
    if (depth >= kMaxJsonDepth) throw TooDeep{};  // `depth` counts the enclosing levels
    return true;
  };
  try {
    out.value = nlohmann::json::parse(std::forward<Input>(input), bound);
  } catch (const TooDeep&) {
    out.value = nlohmann::json(nlohmann::json::value_t::discarded);
    out.error = "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels";
  } catch (const nlohmann::json::exception& e) {
    out.value = nlohmann::json(nlohmann::json::value_t::discarded);
    out.error = std::string("malformed JSON: ") + e.what();
  }
  return out;
}

}  // namespace

BoundedJson ParseBoundedJson(std::string_view text) { return Parse(text); }

BoundedJson ParseBoundedJson(std::istream& in) {
  return Parse(std::string(std::istreambuf_iterator<char>(in), {}));
}

}  // namespace jointdq

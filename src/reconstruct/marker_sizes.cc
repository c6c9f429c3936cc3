#include "reconstruct/marker_sizes.h"

#include <stdexcept>

#include "core/error.h"

namespace jointdq::reconstruct {

std::map<int, double> ParseMarkerSizes(const std::vector<std::string>& args,
                                       const std::string& source) {
  std::map<int, double> out;
  for (const std::string& s : args) {
    const auto colon = s.find(':');
    try {
      if (colon == std::string::npos) throw std::invalid_argument(s);
      size_t used_id = 0, used_mm = 0;
      const std::string id_text = s.substr(0, colon), mm_text = s.substr(colon + 1);
      const int id = std::stoi(id_text, &used_id);
      const double mm = std::stod(mm_text, &used_mm);
      if (used_id != id_text.size() || used_mm != mm_text.size() || !(mm > 0) || id < 0) {
        throw std::invalid_argument(s);
      }
      out[id] = mm;
    } catch (const std::exception&) {
      throw InputError(source + " " + s + ": expected ID:MM, e.g. 16:40");
    }
  }
  return out;
}

}  // namespace jointdq::reconstruct

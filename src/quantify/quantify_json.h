// The JSON report of `jointdq quantify` (schema "jointdq.quantify/1", see docs/quantify.md).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "quantify/quantify.h"

namespace jointdq::quantify {

[[nodiscard]] nlohmann::json QuantifyReportJson(const QuantifyResult& result,
                                                const QuantifyOptions& options,
                                                const std::filesystem::path& mesh_path);

}  // namespace jointdq::quantify

// report.json: the versioned inspection report (schema in docs/report.md).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/colored_mesh.h"
#include "pipeline/inspect.h"
#include "pipeline/joint_window.h"
#include "quantify/quantify.h"
#include "quantify/spalls.h"
#include "reconstruct/reconstruct.h"

namespace jointdq::pipeline {

inline constexpr const char* kReportSchema = "jointdq.report";
inline constexpr int kReportSchemaVersion = 1;

struct ReportInputs {
  const InspectOptions* options = nullptr;
  const quantify::QuantifyOptions* quantify = nullptr;  // the options of both results below
  const quantify::QuantifyResult* red = nullptr;        // the red rule on the colour-masked mesh
  const quantify::QuantifyResult* fused =
      nullptr;  // the fused probability; null when the mesh has none
  // Whether the plan view decided the faces of `red` and `fused` (else their vertices), and the
  // red rule decided the other way (null: not measured).
  bool decided_on_plan = false;
  const quantify::QuantifyResult* other = nullptr;
  const quantify::SpallSummary* spalls = nullptr;  // of the deciding result
  const JointWindow* window = nullptr;             // the stretch of joint measured
  const reconstruct::ReconstructResult* recon = nullptr;
  const ColoredMesh* mesh = nullptr;
  int frames_used = 0;
  std::vector<std::string> stages_reused;
  std::map<std::string, double> timings_s;
  nlohmann::json segment_extra, reconstruct_extra;  // per-stage details kept with the stage
  std::string date;                                 // inspection date YYYY-MM-DD
  std::vector<std::string> warnings;
};

// The current UTC time through std::strftime, e.g. "%Y-%m-%d" for today's date.
[[nodiscard]] std::string FormatUtcNow(const char* strftime_format);

[[nodiscard]] nlohmann::json BuildReportJson(const ReportInputs& in);

}  // namespace jointdq::pipeline

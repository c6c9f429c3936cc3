// What `jointdq run` prints: one inspection, and the summary table of a batch.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pipeline/inspect.h"

namespace jointdq::app {

void PrintInspection(const pipeline::InspectResult& r, const pipeline::InspectOptions& o);

// One line of a batch's summary table.
struct BatchSummaryRow {
  int line = 0;  // in the manifest
  std::string joint_id;
  std::string input;
  std::optional<double> jdi_percent;  // none when the joint failed
  bool acceptable = false;
  std::string error;  // why it failed
};

// "jointdq run --manifest M: N joints, F failed" and the table, on stdout; returns F.
int PrintBatchSummary(const std::string& title, const std::vector<BatchSummaryRow>& rows);

}  // namespace jointdq::app

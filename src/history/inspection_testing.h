// Test inspections shared by the SQLite and PostgreSQL history tests.
#pragma once

#include <string>

#include "history/history.h"

namespace jointdq::history_testing {

using history::Inspection;

// One valid inspection of `joint` on `date` with JDI `jdi` into `report_dir`; the area, verdict
// and report JSON follow from the JDI (L = 500 mm, Dmax = 25 mm).
inline Inspection MakeInspection(const std::string& joint, const std::string& date, double jdi,
                                 const std::string& report_dir) {
  Inspection in;
  in.joint_id = joint;
  in.site = "Route 9 northbound";
  in.date = date;
  in.report_dir = report_dir;
  in.input = "/videos/" + joint + "-" + date + ".mp4";
  in.jdi_percent = jdi;
  in.damage_area_mm2 = jdi / 100.0 * 3 * 500 * 25;
  in.acceptable = jdi < 3;
  in.decided_by = "red";
  in.threshold = 230;
  in.spalls = 2;
  in.max_depth_mm = 4.5;
  in.report_json = R"({"schema":"jointdq.report/1","jdi_percent":)" + std::to_string(jdi) + "}";
  return in;
}

}  // namespace jointdq::history_testing

// The storage behind HistoryDb (private to src/history): one implementation per kind of
// database. HistoryDb validates and normalises every inspection before a store sees it.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "history/history.h"

namespace jointdq::history {

enum class Access { kRead, kWrite, kCreate };

class HistoryStore {
 public:
  virtual ~HistoryStore() = default;

  // Writes one row (valid, recorded_at set, report_dir normalised) in one transaction, replacing
  // the row of the same joint and report folder; returns the new row id.
  virtual int64_t Record(const Inspection& row) = 0;

  // Writes rows (valid, normalised) in one transaction. A row of the same joint and report
  // folder recorded at the same time or later is kept and the incoming one skipped; an earlier
  // one is replaced. Fills added, replaced and kept of the counts.
  virtual void Import(const std::vector<Inspection>& rows, ImportCounts& counts) = 0;

  // Every inspection, by joint id, date, recorded_at and row id.
  [[nodiscard]] virtual std::vector<Inspection> All() const = 0;

  [[nodiscard]] virtual std::vector<Inspection> ForJoint(const std::string& joint_id) const = 0;
  [[nodiscard]] virtual std::vector<std::string> Joints() const = 0;
  [[nodiscard]] virtual std::vector<JointSummary> JointSummaries() const = 0;
  [[nodiscard]] virtual int64_t InspectionCount() const = 0;
};

// The SQLite file at `path` (sqlite_history.cc).
[[nodiscard]] std::unique_ptr<HistoryStore> OpenSqliteStore(const std::filesystem::path& path,
                                                            Access access,
                                                            std::chrono::milliseconds busy_timeout);

// The PostgreSQL database of `location` (postgres_history.cc); `busy_timeout` becomes the
// connection's lock_timeout.
[[nodiscard]] std::unique_ptr<HistoryStore> OpenPostgresStore(
    const HistoryLocation& location, Access access, std::chrono::milliseconds busy_timeout);

// The stored form of a report folder: absolute, lexically normal, without a trailing '/'.
[[nodiscard]] std::string StoredReportDir(const std::string& report_dir);

// SELECT list of the inspection columns, in the order of Inspection's fields (without id).
inline constexpr const char* kInspectionColumns =
    "joint_id, site, date, recorded_at, report_dir, input, jdi_percent, damage_area_mm2, "
    "acceptable, decided_by, threshold, spalls, max_depth_mm, report_json";

}  // namespace jointdq::history

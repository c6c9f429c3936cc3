#include "history/history.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <nlohmann/json.hpp>
#include <system_error>
#include <utility>

#include "core/error.h"
#include "history/history_store.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;

bool IsDigits(const std::string& s, size_t pos, size_t n) {
  if (pos + n > s.size()) return false;
  for (size_t i = pos; i < pos + n; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  }
  return true;
}

int Number(const std::string& s, size_t pos, size_t n) { return std::stoi(s.substr(pos, n)); }

bool IsCalendarDate(const std::string& s) {
  if (s.size() != 10 || !IsDigits(s, 0, 4) || s[4] != '-' || !IsDigits(s, 5, 2) || s[7] != '-' ||
      !IsDigits(s, 8, 2)) {
    return false;
  }
  const std::chrono::year_month_day ymd{std::chrono::year(Number(s, 0, 4)),
                                        std::chrono::month(static_cast<unsigned>(Number(s, 5, 2))),
                                        std::chrono::day(static_cast<unsigned>(Number(s, 8, 2)))};
  return ymd.ok() && ymd.year() >= std::chrono::year(1900);
}

// YYYY-MM-DDTHH:MM:SS[.f...]Z
void ValidateRecordedAt(const std::string& s) {
  const auto bad = [&] {
    return InputError("recorded_at '" + s + "': not a UTC time written YYYY-MM-DDTHH:MM:SS[.fff]Z");
  };
  if (s.size() < 20 || !IsCalendarDate(s.substr(0, 10)) || s[10] != 'T' || !IsDigits(s, 11, 2) ||
      s[13] != ':' || !IsDigits(s, 14, 2) || s[16] != ':' || !IsDigits(s, 17, 2) ||
      s.back() != 'Z') {
    throw bad();
  }
  if (Number(s, 11, 2) > 23 || Number(s, 14, 2) > 59 || Number(s, 17, 2) > 60) throw bad();
  if (s.size() > 20 && (s[19] != '.' || s.size() < 22 || !IsDigits(s, 20, s.size() - 21))) {
    throw bad();
  }
}

void RequireFiniteNonNegative(double v, const char* name) {
  if (!std::isfinite(v) || v < 0) {
    throw InputError(std::string(name) + " " + std::to_string(v) +
                     ": must be a finite number >= 0");
  }
}

}  // namespace

std::string StoredReportDir(const std::string& report_dir) {
  std::error_code ec;
  fs::path p = fs::absolute(fs::path(report_dir), ec);
  if (ec) p = fs::path(report_dir);
  p = p.lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p.string();
}

HistoryDb::HistoryDb(HistoryLocation location, std::unique_ptr<HistoryStore> store, bool read_only)
    : location_(std::move(location)), store_(std::move(store)), read_only_(read_only) {}
HistoryDb::HistoryDb(HistoryDb&&) noexcept = default;
HistoryDb& HistoryDb::operator=(HistoryDb&&) noexcept = default;
HistoryDb::~HistoryDb() = default;

fs::path DefaultHistoryDbPath() {
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) {
    return fs::path(xdg) / "jointdq" / "history.sqlite";
  }
  const char* home = std::getenv("HOME");
  if (home && *home) return fs::path(home) / ".local" / "share" / "jointdq" / "history.sqlite";
  throw InputError(
      "no place for the history database: neither XDG_DATA_HOME nor HOME is set; give --db FILE");
}

void ValidateInspectionDate(const std::string& date) {
  if (!IsCalendarDate(date)) {
    throw InputError("inspection date '" + date +
                     "': not a calendar date written YYYY-MM-DD (e.g. 2024-05-31)");
  }
}

void ValidateJointId(const std::string& joint_id) {
  if (joint_id.empty()) throw InputError("joint id is empty");
  if (joint_id.size() > 200) throw InputError("joint id is longer than 200 characters");
  for (const char c : joint_id) {
    if (std::iscntrl(static_cast<unsigned char>(c))) {
      throw InputError("joint id '" + joint_id + "' contains a control character");
    }
  }
  if (joint_id.front() == ' ' || joint_id.back() == ' ') {
    throw InputError("joint id '" + joint_id + "' starts or ends with a space");
  }
}

void ValidateInspection(const Inspection& in) {
  ValidateJointId(in.joint_id);
  ValidateInspectionDate(in.date);
  if (!in.recorded_at.empty()) ValidateRecordedAt(in.recorded_at);
  if (in.report_dir.empty()) throw InputError("report folder of the inspection is empty");
  RequireFiniteNonNegative(in.jdi_percent, "JDI %");
  RequireFiniteNonNegative(in.damage_area_mm2, "damage area (mm2)");
  RequireFiniteNonNegative(in.max_depth_mm, "max depth (mm)");
  if (in.decided_by != "red" && in.decided_by != "probability") {
    throw InputError("decided_by '" + in.decided_by + "': must be 'red' or 'probability'");
  }
  if (in.threshold < 0 || in.threshold > 255) {
    throw InputError("threshold " + std::to_string(in.threshold) + ": must be 0-255");
  }
  if (in.spalls < 0) throw InputError("spalls " + std::to_string(in.spalls) + ": must be >= 0");
  if (!in.report_json.empty() && !nlohmann::json::accept(in.report_json)) {
    throw InputError("report JSON of the inspection of joint '" + in.joint_id +
                     "' is not valid JSON");
  }
}

std::string UtcTimestampNow() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch());
  const std::time_t secs = static_cast<std::time_t>(ms.count() / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms.count() % 1000));
  return buf;
}

namespace {

std::unique_ptr<HistoryStore> OpenStore(const HistoryLocation& db, Access access,
                                        std::chrono::milliseconds busy_timeout) {
  if (db.is_postgres()) return OpenPostgresStore(db, access, busy_timeout);
  return OpenSqliteStore(db.file(), access, busy_timeout);
}

// `inspection` as the stores keep it: recorded_at set, report_dir normalised. Throws InputError
// for an invalid field.
Inspection StoredInspection(const Inspection& inspection) {
  ValidateInspection(inspection);
  Inspection row = inspection;
  if (row.recorded_at.empty()) row.recorded_at = UtcTimestampNow();
  row.report_dir = StoredReportDir(row.report_dir);
  return row;
}

}  // namespace

HistoryDb HistoryDb::Open(const HistoryLocation& db, bool create,
                          std::chrono::milliseconds busy_timeout) {
  return HistoryDb(db, OpenStore(db, create ? Access::kCreate : Access::kWrite, busy_timeout),
                   /*read_only=*/false);
}

HistoryDb HistoryDb::OpenReadOnly(const HistoryLocation& db,
                                  std::chrono::milliseconds busy_timeout) {
  return HistoryDb(db, OpenStore(db, Access::kRead, busy_timeout), /*read_only=*/true);
}

int64_t HistoryDb::Record(const Inspection& inspection) {
  const Inspection row = StoredInspection(inspection);
  if (read_only_) {
    throw FileError(location_.string(), "cannot record: the history was opened read-only");
  }
  return store_->Record(row);
}

ImportCounts HistoryDb::Import(const HistoryDb& source) {
  if (read_only_) {
    throw FileError(location_.string(), "cannot import: the history was opened read-only");
  }
  std::vector<Inspection> rows = source.store_->All();
  ImportCounts counts;
  counts.inspections = static_cast<int64_t>(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (i == 0 || rows[i].joint_id != rows[i - 1].joint_id) ++counts.joints;
    try {
      rows[i] = StoredInspection(rows[i]);
    } catch (const InputError& e) {
      throw FileError(source.location().string(), "cannot import the inspection of joint '" +
                                                      rows[i].joint_id + "' in " +
                                                      rows[i].report_dir + ": " + e.what());
    }
  }
  store_->Import(rows, counts);
  return counts;
}

std::vector<Inspection> HistoryDb::ForJoint(const std::string& joint_id) const {
  return store_->ForJoint(joint_id);
}

std::vector<std::string> HistoryDb::Joints() const { return store_->Joints(); }

std::vector<JointSummary> HistoryDb::JointSummaries() const { return store_->JointSummaries(); }

int64_t HistoryDb::InspectionCount() const { return store_->InspectionCount(); }

}  // namespace jointdq::history

#include "history/history.h"

#include <sqlite3.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>
#include <utility>

#include "core/error.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;

// PRAGMA application_id of a jointdq history: "JDQH".
constexpr int32_t kApplicationId = 0x4A445148;

constexpr const char* kCreateSchemaSql = R"sql(
CREATE TABLE inspections (
  id              INTEGER PRIMARY KEY,
  joint_id        TEXT    NOT NULL CHECK (length(joint_id) > 0),
  site            TEXT    NOT NULL,
  date            TEXT    NOT NULL CHECK (length(date) = 10),
  recorded_at     TEXT    NOT NULL,
  report_dir      TEXT    NOT NULL CHECK (length(report_dir) > 0),
  input           TEXT    NOT NULL,
  jdi_percent     REAL    NOT NULL CHECK (jdi_percent >= 0),
  damage_area_mm2 REAL    NOT NULL CHECK (damage_area_mm2 >= 0),
  acceptable      INTEGER NOT NULL CHECK (acceptable IN (0, 1)),
  decided_by      TEXT    NOT NULL CHECK (decided_by IN ('red', 'probability')),
  threshold       INTEGER NOT NULL CHECK (threshold BETWEEN 0 AND 255),
  spalls          INTEGER NOT NULL CHECK (spalls >= 0),
  max_depth_mm    REAL    NOT NULL CHECK (max_depth_mm >= 0),
  report_json     TEXT    NOT NULL,
  UNIQUE (joint_id, report_dir)
) STRICT;
CREATE INDEX inspections_by_joint_date ON inspections (joint_id, date, recorded_at);
)sql";

constexpr const char* kInspectionColumns =
    "joint_id, site, date, recorded_at, report_dir, input, jdi_percent, damage_area_mm2, "
    "acceptable, decided_by, threshold, spalls, max_depth_mm, report_json";

std::string Seconds(std::chrono::milliseconds ms) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g s", static_cast<double>(ms.count()) / 1000.0);
  return buf;
}

// The one place SQLite result codes become messages for the user.
[[noreturn]] void ThrowSqlite(sqlite3* db, int rc, const fs::path& path, const std::string& doing,
                              std::chrono::milliseconds busy_timeout = {}) {
  const std::string detail = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw FileError(path,
                      "cannot " + doing + ": the database is locked by another process" +
                          (busy_timeout.count() > 0 ? " (waited " + Seconds(busy_timeout) + ")"
                                                    : std::string()) +
                          "; try again when it has finished");
    case SQLITE_CORRUPT:
      throw FileError(path, "the history database is corrupt (" + detail + ")");
    case SQLITE_NOTADB:
      throw FileError(path, "not a jointdq history database (not an SQLite database file)");
    case SQLITE_READONLY:
      if (rc == SQLITE_READONLY_ROLLBACK) {
        throw FileError(path,
                        "an interrupted write must be rolled back before the history can be "
                        "read, which needs write access to the file and its folder");
      }
      throw FileError(path, "cannot " + doing + ": the database is read-only (" + detail + ")");
    case SQLITE_FULL:
      throw FileError(path, "cannot " + doing + ": the disk is full");
    case SQLITE_CANTOPEN:
      throw FileError(path, "cannot open the history database (" + detail + ")");
    case SQLITE_IOERR:
      throw FileError(path, "cannot " + doing + ": I/O error (" + detail + ")");
    default:
      throw FileError(path, "cannot " + doing + ": " + detail);
  }
}

// A prepared statement with checked binds and steps.
class Statement {
 public:
  Statement(sqlite3* db, const fs::path& path, const char* sql, const std::string& doing)
      : db_(db), path_(path), doing_(doing) {
    const int rc = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) ThrowSqlite(db, rc, path, doing);
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() { sqlite3_finalize(stmt_); }

  void Bind(int i, const std::string& s) {
    Check(sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT));
  }
  void Bind(int i, double v) { Check(sqlite3_bind_double(stmt_, i, v)); }
  void Bind(int i, int64_t v) { Check(sqlite3_bind_int64(stmt_, i, v)); }

  // True while there is a row to read.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    ThrowSqlite(db_, rc, path_, doing_);
  }

  std::string Text(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    return p ? std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt_, col))) : "";
  }
  double Double(int col) const { return sqlite3_column_double(stmt_, col); }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) ThrowSqlite(db_, rc, path_, doing_);
  }
  sqlite3* db_;
  const fs::path& path_;
  std::string doing_;
  sqlite3_stmt* stmt_ = nullptr;
};

void Exec(sqlite3* db, const fs::path& path, const char* sql, const std::string& doing,
          std::chrono::milliseconds busy_timeout = {}) {
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) ThrowSqlite(db, rc, path, doing, busy_timeout);
}

int64_t QueryInt(sqlite3* db, const fs::path& path, const char* sql, const std::string& doing) {
  Statement s(db, path, sql, doing);
  return s.Step() ? s.Int(0) : 0;
}

// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless committed.
class WriteTransaction {
 public:
  WriteTransaction(sqlite3* db, const fs::path& path, std::chrono::milliseconds busy_timeout)
      : db_(db), path_(path), busy_timeout_(busy_timeout) {
    Exec(db_, path_, "BEGIN IMMEDIATE", "start a write", busy_timeout_);
  }
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;
  ~WriteTransaction() {
    if (!committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void Commit() {
    Exec(db_, path_, "COMMIT", "commit the write", busy_timeout_);
    committed_ = true;
  }

 private:
  sqlite3* db_;
  const fs::path& path_;
  std::chrono::milliseconds busy_timeout_;
  bool committed_ = false;
};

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

std::string StoredReportDir(const std::string& report_dir) {
  std::error_code ec;
  fs::path p = fs::absolute(fs::path(report_dir), ec);
  if (ec) p = fs::path(report_dir);
  p = p.lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p.string();
}

Inspection ReadInspection(const Statement& s) {
  Inspection r;
  r.joint_id = s.Text(0);
  r.site = s.Text(1);
  r.date = s.Text(2);
  r.recorded_at = s.Text(3);
  r.report_dir = s.Text(4);
  r.input = s.Text(5);
  r.jdi_percent = s.Double(6);
  r.damage_area_mm2 = s.Double(7);
  r.acceptable = s.Int(8) != 0;
  r.decided_by = s.Text(9);
  r.threshold = static_cast<int>(s.Int(10));
  r.spalls = static_cast<int>(s.Int(11));
  r.max_depth_mm = s.Double(12);
  r.report_json = s.Text(13);
  return r;
}

enum class Access { kRead, kWrite, kCreate };

// What the first bytes of an existing file say, before SQLite touches it.
enum class FileKind { kEmpty, kSqlite };
struct FileHeader {
  FileKind kind = FileKind::kEmpty;
  uint32_t application_id = 0;  // bytes 68-71 of the SQLite header, big-endian
};

FileHeader SniffExistingFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, std::string("cannot read: ") + std::strerror(errno));
  std::array<char, 100> header{};
  in.read(header.data(), header.size());
  const auto n = static_cast<size_t>(in.gcount());
  if (n == 0) return {};
  static constexpr char kMagic[] = "SQLite format 3";  // 16 bytes with the NUL
  if (n < sizeof(kMagic) || std::memcmp(header.data(), kMagic, sizeof(kMagic)) != 0) {
    throw FileError(path, "not a jointdq history database (not an SQLite database file)");
  }
  if (n < header.size()) {
    throw FileError(path, "the history database is corrupt (truncated SQLite header)");
  }
  uint32_t app_id = 0;
  for (int i = 68; i < 72; ++i) app_id = (app_id << 8) | static_cast<unsigned char>(header[i]);
  return {FileKind::kSqlite, app_id};
}

// A writer that died mid-transaction leaves a hot journal, which only a connection that may write
// can roll back. Before a read-only open of a jointdq history, such a connection restores the
// last committed state, as the next writer would. Foreign files are left alone.
void RollBackInterruptedWrite(const fs::path& path, const FileHeader& header) {
  std::error_code ec;
  if (header.kind != FileKind::kSqlite ||
      header.application_id != static_cast<uint32_t>(kApplicationId) ||
      !fs::exists(fs::path(path.string() + "-journal"), ec)) {
    return;
  }
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK &&
      sqlite3_db_readonly(raw, "main") == 0) {
    sqlite3_busy_timeout(raw, 2000);
    sqlite3_exec(raw, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr);
  }
  sqlite3_close_v2(raw);  // errors here surface in the read-only open that follows
}

void CreateSchema(sqlite3* db, const fs::path& path, std::chrono::milliseconds busy_timeout) {
  WriteTransaction t(db, path, busy_timeout);
  // Another process may have created the schema since we looked.
  if (QueryInt(db, path, "PRAGMA application_id", "read the database") == kApplicationId) return;
  if (QueryInt(db, path, "SELECT count(*) FROM sqlite_schema", "read the database") != 0) {
    throw FileError(path, "not a jointdq history database (an SQLite database with other tables)");
  }
  Exec(db, path, kCreateSchemaSql, "create the history tables");
  const std::string pragmas = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                              "; PRAGMA user_version = " + std::to_string(kHistorySchemaVersion);
  Exec(db, path, pragmas.c_str(), "create the history tables");
  t.Commit();
}

// Refuses anything that is not a jointdq history of a version this jointdq reads. Only reads.
// Returns false for an empty SQLite database (no tables, no ids), which `create` may initialise.
bool IdentifyHistory(sqlite3* db, const fs::path& path) {
  const int64_t app_id = QueryInt(db, path, "PRAGMA application_id", "read the database");
  const int64_t version = QueryInt(db, path, "PRAGMA user_version", "read the database");
  const int64_t objects =
      QueryInt(db, path, "SELECT count(*) FROM sqlite_schema", "read the database");
  if (app_id != kApplicationId) {
    if (app_id == 0 && version == 0 && objects == 0) return false;
    throw FileError(path,
                    "not a jointdq history database (an SQLite database of another program or "
                    "with other tables); it was not modified");
  }
  if (version > kHistorySchemaVersion) {
    throw FileError(path, "written by a newer jointdq (history schema version " +
                              std::to_string(version) + ", this jointdq reads up to version " +
                              std::to_string(kHistorySchemaVersion) + "); upgrade jointdq");
  }
  if (version < 1 ||
      QueryInt(db, path,
               "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'inspections'",
               "read the database") != 1) {
    throw FileError(path, "the history database is corrupt (the inspections table is missing)");
  }
  Statement check(db, path, "PRAGMA quick_check(1)", "check the database");
  const std::string verdict = check.Step() ? check.Text(0) : "no answer";
  if (verdict != "ok") throw FileError(path, "the history database is corrupt (" + verdict + ")");
  return true;
}

std::unique_ptr<sqlite3, HistoryDb::Closer> OpenConnection(const fs::path& path, Access access,
                                                           std::chrono::milliseconds busy_timeout) {
  if (path.empty()) throw InputError("history database path is empty");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  bool created = false;
  if (fs::is_directory(st)) throw FileError(path, "is a folder, not a history database file");
  if (!fs::exists(st)) {
    if (access != Access::kCreate) {
      throw FileError(path,
                      "no history database here (inspections are recorded by 'jointdq run "
                      "--joint-id ID'; give another one with --db)");
    }
    const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
    fs::create_directories(parent, ec);
    if (ec) {
      throw FileError(path, "cannot create the folder '" + parent.string() + "': " + ec.message());
    }
    created = true;
  } else {
    if (!fs::is_regular_file(st)) throw FileError(path, "not a regular file");
    const FileHeader header = SniffExistingFile(path);
    if (header.kind == FileKind::kEmpty && access != Access::kCreate) {
      throw FileError(path, "is an empty file, not a jointdq history database");
    }
    if (access == Access::kRead) RollBackInterruptedWrite(path, header);
  }
  if (access != Access::kRead) {
    const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (::access(parent.c_str(), W_OK) != 0) {
      throw FileError(path, "cannot record: the folder '" + parent.string() +
                                "' is not writable (SQLite writes its journal beside the "
                                "database)");
    }
  }

  sqlite3* raw = nullptr;
  int flags = access == Access::kRead ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (access == Access::kCreate) flags |= SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  std::unique_ptr<sqlite3, HistoryDb::Closer> db(raw);
  if (rc != SQLITE_OK) ThrowSqlite(raw, rc, path, "open the history database");
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_busy_timeout(raw, static_cast<int>(busy_timeout.count()));
  if (access != Access::kRead && sqlite3_db_readonly(raw, "main") == 1) {
    throw FileError(path,
                    "cannot record: the history database is read-only (check its permissions)");
  }
  // Never run SQL functions from a foreign schema's triggers or views.
  Exec(raw, path, "PRAGMA trusted_schema = OFF", "open the history database");

  try {
    if (!IdentifyHistory(raw, path)) {
      if (access != Access::kCreate) {
        throw FileError(path, "is an empty SQLite database, not a jointdq history database");
      }
      CreateSchema(raw, path, busy_timeout);
      IdentifyHistory(raw, path);
    }
  } catch (const InputError&) {
    db.reset();
    if (created) fs::remove(path, ec);  // only a file this call created, never a user's file
    throw;
  }
  if (access != Access::kRead) {
    Exec(raw, path, "PRAGMA synchronous = FULL", "open the history database");
  }
  return db;
}

}  // namespace

void HistoryDb::Closer::operator()(sqlite3* db) const { sqlite3_close_v2(db); }

HistoryDb::HistoryDb(fs::path path, std::unique_ptr<sqlite3, Closer> db)
    : path_(std::move(path)), db_(std::move(db)) {}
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

HistoryDb HistoryDb::Open(const fs::path& db, bool create, std::chrono::milliseconds busy_timeout) {
  auto conn = OpenConnection(db, create ? Access::kCreate : Access::kWrite, busy_timeout);
  HistoryDb h(db, std::move(conn));
  h.busy_timeout_ = busy_timeout;
  return h;
}

HistoryDb HistoryDb::OpenReadOnly(const fs::path& db, std::chrono::milliseconds busy_timeout) {
  auto conn = OpenConnection(db, Access::kRead, busy_timeout);
  HistoryDb h(db, std::move(conn));
  h.busy_timeout_ = busy_timeout;
  h.read_only_ = true;
  return h;
}

int64_t HistoryDb::Record(const Inspection& inspection) {
  ValidateInspection(inspection);
  if (read_only_) throw FileError(path_, "cannot record: the history was opened read-only");
  Inspection row = inspection;
  if (row.recorded_at.empty()) row.recorded_at = UtcTimestampNow();
  row.report_dir = StoredReportDir(row.report_dir);

  sqlite3* db = db_.get();
  WriteTransaction t(db, path_, busy_timeout_);
  {
    Statement del(db, path_, "DELETE FROM inspections WHERE joint_id = ?1 AND report_dir = ?2",
                  "record the inspection");
    del.Bind(1, row.joint_id);
    del.Bind(2, row.report_dir);
    del.Step();
  }
  const std::string sql = std::string("INSERT INTO inspections (") + kInspectionColumns +
                          ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)";
  Statement ins(db, path_, sql.c_str(), "record the inspection");
  ins.Bind(1, row.joint_id);
  ins.Bind(2, row.site);
  ins.Bind(3, row.date);
  ins.Bind(4, row.recorded_at);
  ins.Bind(5, row.report_dir);
  ins.Bind(6, row.input);
  ins.Bind(7, row.jdi_percent);
  ins.Bind(8, row.damage_area_mm2);
  ins.Bind(9, int64_t{row.acceptable ? 1 : 0});
  ins.Bind(10, row.decided_by);
  ins.Bind(11, int64_t{row.threshold});
  ins.Bind(12, int64_t{row.spalls});
  ins.Bind(13, row.max_depth_mm);
  ins.Bind(14, row.report_json);
  ins.Step();
  const int64_t id = sqlite3_last_insert_rowid(db);
  t.Commit();
  return id;
}

std::vector<Inspection> HistoryDb::ForJoint(const std::string& joint_id) const {
  const std::string sql = std::string("SELECT ") + kInspectionColumns +
                          " FROM inspections WHERE joint_id = ?1 ORDER BY date, recorded_at, id";
  Statement s(db_.get(), path_, sql.c_str(), "read the history");
  s.Bind(1, joint_id);
  std::vector<Inspection> out;
  while (s.Step()) out.push_back(ReadInspection(s));
  return out;
}

std::vector<std::string> HistoryDb::Joints() const {
  Statement s(db_.get(), path_, "SELECT DISTINCT joint_id FROM inspections ORDER BY joint_id",
              "read the history");
  std::vector<std::string> out;
  while (s.Step()) out.push_back(s.Text(0));
  return out;
}

std::vector<JointSummary> HistoryDb::JointSummaries() const {
  Statement s(db_.get(), path_, R"sql(
    SELECT joint_id, site, n, first_date, last_date, jdi_percent, acceptable FROM (
      SELECT joint_id, site, jdi_percent, acceptable,
             count(*) OVER w AS n, min(date) OVER w AS first_date, max(date) OVER w AS last_date,
             row_number() OVER (PARTITION BY joint_id
                                ORDER BY date DESC, recorded_at DESC, id DESC) AS latest
      FROM inspections WINDOW w AS (PARTITION BY joint_id))
    WHERE latest = 1 ORDER BY joint_id)sql",
              "read the history");
  std::vector<JointSummary> out;
  while (s.Step()) {
    JointSummary j;
    j.joint_id = s.Text(0);
    j.site = s.Text(1);
    j.inspections = s.Int(2);
    j.first_date = s.Text(3);
    j.last_date = s.Text(4);
    j.latest_jdi_percent = s.Double(5);
    j.latest_acceptable = s.Int(6) != 0;
    out.push_back(std::move(j));
  }
  return out;
}

int64_t HistoryDb::InspectionCount() const {
  return QueryInt(db_.get(), path_, "SELECT count(*) FROM inspections", "read the history");
}

}  // namespace jointdq::history

// The SQLite store of the joint history: one file, a rollback journal, synchronous=FULL, one
// BEGIN IMMEDIATE transaction per write (docs/history.md).
#include <sqlite3.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>

#include "core/error.h"
#include "history/history_store.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;

struct Closer {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using SqlitePtr = std::unique_ptr<sqlite3, Closer>;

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

SqlitePtr OpenConnection(const fs::path& path, Access access,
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
  SqlitePtr db(raw);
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

void InsertRow(sqlite3* db, const fs::path& path, const Inspection& row, const std::string& doing) {
  const std::string sql = std::string("INSERT INTO inspections (") + kInspectionColumns +
                          ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)";
  Statement ins(db, path, sql.c_str(), doing);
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
}

// Deletes the row of the joint and report folder of `row`; true when there was one.
bool DeleteRow(sqlite3* db, const fs::path& path, const Inspection& row, const std::string& doing) {
  Statement del(db, path, "DELETE FROM inspections WHERE joint_id = ?1 AND report_dir = ?2", doing);
  del.Bind(1, row.joint_id);
  del.Bind(2, row.report_dir);
  del.Step();
  return sqlite3_changes(db) > 0;
}

class SqliteStore final : public HistoryStore {
 public:
  SqliteStore(fs::path path, SqlitePtr db, std::chrono::milliseconds busy_timeout)
      : path_(std::move(path)), db_(std::move(db)), busy_timeout_(busy_timeout) {}

  int64_t Record(const Inspection& row) override {
    sqlite3* db = db_.get();
    WriteTransaction t(db, path_, busy_timeout_);
    DeleteRow(db, path_, row, "record the inspection");
    InsertRow(db, path_, row, "record the inspection");
    const int64_t id = sqlite3_last_insert_rowid(db);
    t.Commit();
    return id;
  }

  void Import(const std::vector<Inspection>& rows, ImportCounts& counts) override {
    const std::string doing = "import the inspections";
    sqlite3* db = db_.get();
    WriteTransaction t(db, path_, busy_timeout_);
    for (const Inspection& row : rows) {
      Statement find(db, path_,
                     "SELECT recorded_at FROM inspections WHERE joint_id = ?1 AND report_dir = ?2",
                     doing);
      find.Bind(1, row.joint_id);
      find.Bind(2, row.report_dir);
      if (find.Step() && find.Text(0) >= row.recorded_at) {
        ++counts.kept;
        continue;
      }
      ++(DeleteRow(db, path_, row, doing) ? counts.replaced : counts.added);
      InsertRow(db, path_, row, doing);
    }
    t.Commit();
  }

  std::vector<Inspection> All() const override {
    return Select(std::string("SELECT ") + kInspectionColumns +
                      " FROM inspections ORDER BY joint_id, date, recorded_at, id",
                  nullptr);
  }

  std::vector<Inspection> ForJoint(const std::string& joint_id) const override {
    return Select(std::string("SELECT ") + kInspectionColumns +
                      " FROM inspections WHERE joint_id = ?1 ORDER BY date, recorded_at, id",
                  &joint_id);
  }

  std::vector<std::string> Joints() const override {
    Statement s(db_.get(), path_, "SELECT DISTINCT joint_id FROM inspections ORDER BY joint_id",
                "read the history");
    std::vector<std::string> out;
    while (s.Step()) out.push_back(s.Text(0));
    return out;
  }

  std::vector<JointSummary> JointSummaries() const override {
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

  int64_t InspectionCount() const override {
    return QueryInt(db_.get(), path_, "SELECT count(*) FROM inspections", "read the history");
  }

 private:
  // The inspections a SELECT of kInspectionColumns returns, with ?1 bound to `joint_id` if given.
  std::vector<Inspection> Select(const std::string& sql, const std::string* joint_id) const {
    Statement s(db_.get(), path_, sql.c_str(), "read the history");
    if (joint_id) s.Bind(1, *joint_id);
    std::vector<Inspection> out;
    while (s.Step()) out.push_back(ReadInspection(s));
    return out;
  }

  fs::path path_;
  SqlitePtr db_;
  std::chrono::milliseconds busy_timeout_;
};

}  // namespace

std::unique_ptr<HistoryStore> OpenSqliteStore(const fs::path& path, Access access,
                                              std::chrono::milliseconds busy_timeout) {
  return std::make_unique<SqliteStore>(path, OpenConnection(path, access, busy_timeout),
                                       busy_timeout);
}

}  // namespace jointdq::history

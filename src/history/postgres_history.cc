// The PostgreSQL store of the joint history: the SQLite file's table in a database that many
// machines share (docs/history.md, "PostgreSQL"). Identity and version are rows of the table
// jointdq_history_meta; every write is one transaction; creating the tables is serialised by a
// transaction-level advisory lock, so any number of processes may start on an empty database.
#include <libpq-fe.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "history/history_store.h"

namespace jointdq::history {
namespace {

// Key of the advisory lock taken while the tables are created: "JDQH" and 1.
constexpr int64_t kSchemaLockKey = 0x4A44514800000001;

// jointdq_history_meta's application value of a jointdq history.
constexpr const char* kApplication = "jointdq-history";

// Seconds libpq waits for a server unless the URI or PGCONNECT_TIMEOUT says otherwise.
constexpr const char* kConnectTimeoutS = "10";

// The SQLite schema in PostgreSQL types. Text compares bytewise (COLLATE "C"), as SQLite's does,
// so both stores sort joints and dates alike.
constexpr const char* kCreateSchemaSql = R"sql(
CREATE TABLE inspections (
  id              bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  joint_id        text COLLATE "C" NOT NULL CHECK (length(joint_id) > 0),
  site            text COLLATE "C" NOT NULL,
  date            text COLLATE "C" NOT NULL CHECK (length(date) = 10),
  recorded_at     text COLLATE "C" NOT NULL,
  report_dir      text COLLATE "C" NOT NULL CHECK (length(report_dir) > 0),
  input           text COLLATE "C" NOT NULL,
  jdi_percent     double precision NOT NULL CHECK (jdi_percent >= 0),
  damage_area_mm2 double precision NOT NULL CHECK (damage_area_mm2 >= 0),
  acceptable      boolean NOT NULL,
  decided_by      text COLLATE "C" NOT NULL CHECK (decided_by IN ('red', 'probability')),
  threshold       integer NOT NULL CHECK (threshold BETWEEN 0 AND 255),
  spalls          integer NOT NULL CHECK (spalls >= 0),
  max_depth_mm    double precision NOT NULL CHECK (max_depth_mm >= 0),
  report_json     text NOT NULL,
  UNIQUE (joint_id, report_dir)
);
CREATE INDEX inspections_by_joint_date ON inspections (joint_id, date, recorded_at);
CREATE TABLE jointdq_history_meta (key text PRIMARY KEY, value text NOT NULL);
)sql";

// A re-run into the same report folder replaces the row and, as in SQLite, gets a new id.
constexpr const char* kUpsertSql = R"sql(
INSERT INTO inspections AS old (joint_id, site, date, recorded_at, report_dir, input, jdi_percent,
    damage_area_mm2, acceptable, decided_by, threshold, spalls, max_depth_mm, report_json)
VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)
ON CONFLICT (joint_id, report_dir) DO UPDATE SET id = DEFAULT, site = EXCLUDED.site,
    date = EXCLUDED.date, recorded_at = EXCLUDED.recorded_at, input = EXCLUDED.input,
    jdi_percent = EXCLUDED.jdi_percent, damage_area_mm2 = EXCLUDED.damage_area_mm2,
    acceptable = EXCLUDED.acceptable, decided_by = EXCLUDED.decided_by,
    threshold = EXCLUDED.threshold, spalls = EXCLUDED.spalls,
    max_depth_mm = EXCLUDED.max_depth_mm, report_json = EXCLUDED.report_json
)sql";

struct ConnCloser {
  void operator()(PGconn* c) const { PQfinish(c); }
};
struct ResultCloser {
  void operator()(PGresult* r) const { PQclear(r); }
};
using PgConn = std::unique_ptr<PGconn, ConnCloser>;
using PgResult = std::unique_ptr<PGresult, ResultCloser>;

// The first line of a libpq message, without trailing white space.
std::string FirstLine(const char* text) {
  std::string s = text ? text : "";
  s = s.substr(0, s.find('\n'));
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s.empty() ? "unknown error" : s;
}

std::string Seconds(std::chrono::milliseconds ms) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g s", static_cast<double>(ms.count()) / 1000.0);
  return buf;
}

std::string Text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

void WarnOnceIfPasswordInUri(const HistoryLocation& location) {
  static std::once_flag once;
  if (!UriHasPassword(location.uri())) return;
  std::call_once(once, [&] {
    spdlog::warn(
        "the history database URI {} holds a password, which other users of this machine can "
        "see in the process list; leave it out of the URI and keep it in ~/.pgpass (or "
        "PGPASSFILE, PGPASSWORD, a PGSERVICE service file)",
        location.string());
  });
}

PgConn Connect(const HistoryLocation& location) {
  // Entries before dbname give way to the URI's own parameters; client_encoding after it wins.
  std::vector<const char*> keys, values;
  if (!std::getenv("PGCONNECT_TIMEOUT")) {
    keys.push_back("connect_timeout");
    values.push_back(kConnectTimeoutS);
  }
  keys.insert(keys.end(), {"fallback_application_name", "dbname", "client_encoding", nullptr});
  values.insert(values.end(), {"jointdq", location.uri().c_str(), "UTF8", nullptr});
  PgConn conn(PQconnectdbParams(keys.data(), values.data(), /*expand_dbname=*/1));
  if (!conn || PQstatus(conn.get()) != CONNECTION_OK) {
    // libpq may quote a malformed part of the URI, the password included.
    const std::string detail = conn ? FirstLine(PQerrorMessage(conn.get())) : "out of memory";
    throw InputError("cannot connect to the history database " + location.string() + ": " +
                     ScrubUriPasswords(detail, location.uri()));
  }
  PQsetNoticeProcessor(
      conn.get(), [](void*, const char* message) { spdlog::debug("{}", FirstLine(message)); },
      nullptr);
  return conn;
}

// One connection and the one place its failures become messages for the user.
class Connection {
 public:
  Connection(PgConn conn, const HistoryLocation& location, std::chrono::milliseconds busy_timeout)
      : conn_(std::move(conn)),
        uri_(location.uri()),
        name_(location.string()),
        busy_timeout_(busy_timeout) {}

  PGconn* get() const { return conn_.get(); }
  const std::string& name() const { return name_; }

  // Runs one statement with text parameters; the result, successful or not.
  PgResult Run(const std::string& sql, const std::vector<std::string>& params = {}) const {
    std::vector<const char*> values;
    for (const std::string& p : params) values.push_back(p.c_str());
    return PgResult(PQexecParams(conn_.get(), sql.c_str(), static_cast<int>(values.size()), nullptr,
                                 values.data(), nullptr, nullptr, 0));
  }

  // Runs one statement; throws InputError unless it succeeded.
  PgResult Exec(const std::string& sql, const std::vector<std::string>& params,
                const std::string& doing) const {
    PgResult r = Run(sql, params);
    if (!Succeeded(r.get())) Throw(r.get(), doing);
    return r;
  }

  // Runs statements without parameters (the schema); throws InputError unless all succeeded.
  void ExecScript(const char* sql, const std::string& doing) const {
    PgResult r(PQexec(conn_.get(), sql));
    if (!Succeeded(r.get())) Throw(r.get(), doing);
  }

  static bool Succeeded(const PGresult* r) {
    const ExecStatusType s = PQresultStatus(r);
    return r && (s == PGRES_COMMAND_OK || s == PGRES_TUPLES_OK);
  }

  static std::string SqlState(const PGresult* r) {
    const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
    return state ? state : "";
  }

  [[noreturn]] void Throw(const PGresult* r, const std::string& doing) const {
    const char* primary = r ? PQresultErrorField(r, PG_DIAG_MESSAGE_PRIMARY) : nullptr;
    const std::string detail =
        ScrubUriPasswords(FirstLine(primary ? primary : PQerrorMessage(conn_.get())), uri_);
    const std::string state = SqlState(r);
    if (PQstatus(conn_.get()) == CONNECTION_BAD) {
      throw FileError(
          name_, "cannot " + doing + ": the connection to the server was lost (" + detail + ")");
    }
    if (state == "55P03") {  // lock_not_available: lock_timeout expired
      throw FileError(name_, "cannot " + doing +
                                 ": the database is locked by another process (waited " +
                                 Seconds(busy_timeout_) + "); try again when it has finished");
    }
    if (state == "25006") {  // read_only_sql_transaction
      throw FileError(name_, "cannot " + doing + ": the database is read-only (" + detail + ")");
    }
    throw FileError(name_, "cannot " + doing + ": " + detail);
  }

 private:
  PgConn conn_;
  std::string uri_;   // for libpq's messages only: may hold a password
  std::string name_;  // printable
  std::chrono::milliseconds busy_timeout_;
};

// BEGIN (read committed) on construction; ROLLBACK on destruction unless committed.
class Transaction {
 public:
  Transaction(const Connection& c, const std::string& doing) : c_(c), doing_(doing) {
    c_.Exec("BEGIN ISOLATION LEVEL READ COMMITTED", {}, doing_);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction() {
    if (!committed_) PQclear(PQexec(c_.get(), "ROLLBACK"));
  }
  void Commit() {
    c_.Exec("COMMIT", {}, doing_);
    committed_ = true;
  }

 private:
  const Connection& c_;
  std::string doing_;
  bool committed_ = false;
};

int64_t Int(const PGresult* r, int row, int col) {
  return std::strtoll(PQgetvalue(r, row, col), nullptr, 10);
}
double Double(const PGresult* r, int row, int col) {
  return std::strtod(PQgetvalue(r, row, col), nullptr);
}
bool Bool(const PGresult* r, int row, int col) { return PQgetvalue(r, row, col)[0] == 't'; }
std::string Str(const PGresult* r, int row, int col) {
  return std::string(PQgetvalue(r, row, col), static_cast<size_t>(PQgetlength(r, row, col)));
}

Inspection ReadInspection(const PGresult* r, int row) {
  Inspection in;
  in.joint_id = Str(r, row, 0);
  in.site = Str(r, row, 1);
  in.date = Str(r, row, 2);
  in.recorded_at = Str(r, row, 3);
  in.report_dir = Str(r, row, 4);
  in.input = Str(r, row, 5);
  in.jdi_percent = Double(r, row, 6);
  in.damage_area_mm2 = Double(r, row, 7);
  in.acceptable = Bool(r, row, 8);
  in.decided_by = Str(r, row, 9);
  in.threshold = static_cast<int>(Int(r, row, 10));
  in.spalls = static_cast<int>(Int(r, row, 11));
  in.max_depth_mm = Double(r, row, 12);
  in.report_json = Str(r, row, 13);
  return in;
}

std::vector<std::string> Params(const Inspection& in) {
  return {in.joint_id,
          in.site,
          in.date,
          in.recorded_at,
          in.report_dir,
          in.input,
          Text(in.jdi_percent),
          Text(in.damage_area_mm2),
          in.acceptable ? "true" : "false",
          in.decided_by,
          std::to_string(in.threshold),
          std::to_string(in.spalls),
          Text(in.max_depth_mm),
          in.report_json};
}

enum class SchemaState { kEmpty, kHistory };

// The schema version in jointdq_history_meta of a database that has that table. Only reads.
int64_t MetaSchemaVersion(const Connection& c) {
  const std::string& name = c.name();
  PgResult r = c.Run(
      "SELECT key, value FROM jointdq_history_meta WHERE key IN ('application', "
      "'schema_version')");
  if (!Connection::Succeeded(r.get())) {
    if (Connection::SqlState(r.get()) != "42703") c.Throw(r.get(), "read the database");
    throw FileError(name,
                    "not a jointdq history database (its table jointdq_history_meta is not "
                    "jointdq's); it was not modified");
  }
  std::string application, version;
  for (int i = 0; i < PQntuples(r.get()); ++i) {
    (Str(r.get(), i, 0) == "application" ? application : version) = Str(r.get(), i, 1);
  }
  if (application != kApplication) {
    throw FileError(name,
                    "not a jointdq history database (jointdq_history_meta names application '" +
                        application + "', not '" + kApplication + "'); it was not modified");
  }
  int64_t n = 0;
  const auto [end, ec] = std::from_chars(version.data(), version.data() + version.size(), n);
  if (ec != std::errc() || end != version.data() + version.size()) {
    throw FileError(name, "the history database is corrupt (schema_version '" + version +
                              "' in jointdq_history_meta is not a number)");
  }
  return n;
}

// Refuses anything that is not a jointdq history of a version this jointdq reads. Only reads.
// kEmpty: neither table exists, so `create` may make them.
SchemaState Identify(const Connection& c) {
  // The catalog itself, not to_regclass(): a process that waited for the schema lock must see the
  // tables another one has just created, which a cached "no such table" would hide.
  PgResult r = c.Exec(R"sql(
    SELECT coalesce(bool_or(c.relname = 'jointdq_history_meta'), false),
           coalesce(bool_or(c.relname = 'inspections'), false)
    FROM pg_catalog.pg_class c JOIN pg_catalog.pg_namespace n ON n.oid = c.relnamespace
    WHERE c.relname IN ('jointdq_history_meta', 'inspections')
      AND n.nspname = ANY (current_schemas(false)))sql",
                      {}, "read the database");
  const bool meta = Bool(r.get(), 0, 0), inspections = Bool(r.get(), 0, 1);
  if (!meta) {
    if (!inspections) return SchemaState::kEmpty;
    throw FileError(c.name(),
                    "not a jointdq history database (it has a table 'inspections' of another "
                    "program and no jointdq_history_meta); it was not modified");
  }
  const int64_t version = MetaSchemaVersion(c);
  if (version > kHistorySchemaVersion) {
    throw FileError(c.name(), "written by a newer jointdq (history schema version " +
                                  std::to_string(version) + ", this jointdq reads up to version " +
                                  std::to_string(kHistorySchemaVersion) + "); upgrade jointdq");
  }
  if (version < 1 || !inspections) {
    throw FileError(c.name(), "the history database is corrupt (the inspections table is missing)");
  }
  return SchemaState::kHistory;
}

void CreateSchema(const Connection& c) {
  const std::string doing = "create the history tables";
  Transaction t(c, doing);
  // Waits (up to lock_timeout) for another jointdq that is creating them.
  c.Exec("SELECT pg_advisory_xact_lock(" + std::to_string(kSchemaLockKey) + ")", {}, doing);
  // Another process may have created them since we looked.
  if (Identify(c) == SchemaState::kHistory) {
    t.Commit();
    return;
  }
  c.ExecScript(kCreateSchemaSql, doing);
  c.Exec(
      "INSERT INTO jointdq_history_meta (key, value) VALUES ('application', $1), "
      "('schema_version', $2)",
      {kApplication, std::to_string(kHistorySchemaVersion)}, doing);
  t.Commit();
}

class PostgresStore final : public HistoryStore {
 public:
  explicit PostgresStore(std::unique_ptr<Connection> c) : c_(std::move(c)) {}

  int64_t Record(const Inspection& row) override {
    const PgResult r =
        c_->Exec(std::string(kUpsertSql) + " RETURNING id", Params(row), "record the inspection");
    return Int(r.get(), 0, 0);
  }

  void Import(const std::vector<Inspection>& rows, ImportCounts& counts) override {
    const std::string doing = "import the inspections";
    Transaction t(*c_, doing);
    // Recording waits until the import is committed, so that the counts are exact.
    c_->Exec("LOCK TABLE inspections IN SHARE ROW EXCLUSIVE MODE", {}, doing);
    const int64_t before = Count(doing);
    const std::string sql =
        std::string(kUpsertSql) + " WHERE old.recorded_at < EXCLUDED.recorded_at RETURNING id";
    int64_t written = 0;
    for (const Inspection& row : rows) {
      const PgResult r = c_->Exec(sql, Params(row), doing);
      ++(PQntuples(r.get()) == 0 ? counts.kept : written);
    }
    counts.added = Count(doing) - before;
    counts.replaced = written - counts.added;
    t.Commit();
  }

  std::vector<Inspection> All() const override {
    return Select(std::string("SELECT ") + kInspectionColumns +
                      " FROM inspections ORDER BY joint_id, date, recorded_at, id",
                  {});
  }

  std::vector<Inspection> ForJoint(const std::string& joint_id) const override {
    return Select(std::string("SELECT ") + kInspectionColumns +
                      " FROM inspections WHERE joint_id = $1 ORDER BY date, recorded_at, id",
                  {joint_id});
  }

  std::vector<std::string> Joints() const override {
    const PgResult r = c_->Exec("SELECT DISTINCT joint_id FROM inspections ORDER BY joint_id", {},
                                "read the history");
    std::vector<std::string> out;
    for (int i = 0; i < PQntuples(r.get()); ++i) out.push_back(Str(r.get(), i, 0));
    return out;
  }

  std::vector<JointSummary> JointSummaries() const override {
    const PgResult r = c_->Exec(R"sql(
    SELECT joint_id, site, n, first_date, last_date, jdi_percent, acceptable FROM (
      SELECT joint_id, site, jdi_percent, acceptable,
             count(*) OVER w AS n, min(date) OVER w AS first_date, max(date) OVER w AS last_date,
             row_number() OVER (PARTITION BY joint_id
                                ORDER BY date DESC, recorded_at DESC, id DESC) AS latest
      FROM inspections WINDOW w AS (PARTITION BY joint_id)) AS per_joint
    WHERE latest = 1 ORDER BY joint_id)sql",
                                {}, "read the history");
    std::vector<JointSummary> out;
    for (int i = 0; i < PQntuples(r.get()); ++i) {
      JointSummary j;
      j.joint_id = Str(r.get(), i, 0);
      j.site = Str(r.get(), i, 1);
      j.inspections = Int(r.get(), i, 2);
      j.first_date = Str(r.get(), i, 3);
      j.last_date = Str(r.get(), i, 4);
      j.latest_jdi_percent = Double(r.get(), i, 5);
      j.latest_acceptable = Bool(r.get(), i, 6);
      out.push_back(std::move(j));
    }
    return out;
  }

  int64_t InspectionCount() const override { return Count("read the history"); }

 private:
  int64_t Count(const std::string& doing) const {
    const PgResult r = c_->Exec("SELECT count(*) FROM inspections", {}, doing);
    return Int(r.get(), 0, 0);
  }

  std::vector<Inspection> Select(const std::string& sql,
                                 const std::vector<std::string>& params) const {
    const PgResult r = c_->Exec(sql, params, "read the history");
    std::vector<Inspection> out;
    for (int i = 0; i < PQntuples(r.get()); ++i) out.push_back(ReadInspection(r.get(), i));
    return out;
  }

  std::unique_ptr<Connection> c_;
};

}  // namespace

std::unique_ptr<HistoryStore> OpenPostgresStore(const HistoryLocation& location, Access access,
                                                std::chrono::milliseconds busy_timeout) {
  WarnOnceIfPasswordInUri(location);
  auto c = std::make_unique<Connection>(Connect(location), location, busy_timeout);
  // lock_timeout 0 would wait for ever; SQLite's busy timeout 0 gives up at once.
  const std::string lock_timeout = std::to_string(std::max<int64_t>(1, busy_timeout.count()));
  c->Exec(
      "SELECT set_config('lock_timeout', $1, false), "
      "set_config('default_transaction_read_only', $2, false)",
      {lock_timeout + "ms", access == Access::kRead ? "on" : "off"}, "open the history");
  if (Identify(*c) == SchemaState::kEmpty) {
    if (access != Access::kCreate) {
      throw FileError(c->name(),
                      "no jointdq history in this database (inspections are recorded by "
                      "'jointdq run --joint-id ID --db URI')");
    }
    CreateSchema(*c);
  }
  return std::make_unique<PostgresStore>(std::move(c));
}

}  // namespace jointdq::history

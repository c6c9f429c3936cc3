// The PostgreSQL store against a throwaway PostgreSQL server (src/testing/postgres_server.h),
// compared with the SQLite store on the same inspections; and `jointdq history` on it.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "history/history.h"
#include "history/inspection_testing.h"
#include "testing/postgres_server.h"
#include "testing/run_command.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;
using history_testing::MakeInspection;
using testing::TemporaryPostgres;

// Expects `f` to throw InputError whose one-line message contains each of `parts`; returns it.
template <typename F>
std::string ExpectInputError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    for (const std::string& p : parts) {
      EXPECT_NE(message.find(p), std::string::npos) << message << " lacks " << p;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
  }
  return "";
}

void ExpectSameInspection(const Inspection& a, const Inspection& b) {
  EXPECT_EQ(a.joint_id, b.joint_id);
  EXPECT_EQ(a.site, b.site);
  EXPECT_EQ(a.date, b.date);
  EXPECT_EQ(a.recorded_at, b.recorded_at);
  EXPECT_EQ(a.report_dir, b.report_dir);
  EXPECT_EQ(a.input, b.input);
  EXPECT_EQ(a.jdi_percent, b.jdi_percent);  // exactly: doubles survive the text protocol
  EXPECT_EQ(a.damage_area_mm2, b.damage_area_mm2);
  EXPECT_EQ(a.acceptable, b.acceptable);
  EXPECT_EQ(a.decided_by, b.decided_by);
  EXPECT_EQ(a.threshold, b.threshold);
  EXPECT_EQ(a.spalls, b.spalls);
  EXPECT_EQ(a.max_depth_mm, b.max_depth_mm);
  EXPECT_EQ(a.report_json, b.report_json);
}

// Everything two histories can be asked, compared.
void ExpectSameHistory(const HistoryDb& a, const HistoryDb& b) {
  ASSERT_EQ(a.Joints(), b.Joints());
  EXPECT_EQ(a.InspectionCount(), b.InspectionCount());
  for (const std::string& joint : a.Joints()) {
    SCOPED_TRACE(joint);
    const std::vector<Inspection> ra = a.ForJoint(joint), rb = b.ForJoint(joint);
    ASSERT_EQ(ra.size(), rb.size());
    for (size_t i = 0; i < ra.size(); ++i) ExpectSameInspection(ra[i], rb[i]);
  }
  const std::vector<JointSummary> sa = a.JointSummaries(), sb = b.JointSummaries();
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].joint_id, sb[i].joint_id);
    EXPECT_EQ(sa[i].site, sb[i].site);
    EXPECT_EQ(sa[i].inspections, sb[i].inspections);
    EXPECT_EQ(sa[i].first_date, sb[i].first_date);
    EXPECT_EQ(sa[i].last_date, sb[i].last_date);
    EXPECT_EQ(sa[i].latest_jdi_percent, sb[i].latest_jdi_percent);
    EXPECT_EQ(sa[i].latest_acceptable, sb[i].latest_acceptable);
  }
}

std::string Two(int n) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02d", n);
  return buf;
}

class PostgresHistoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = TemporaryPostgres::Unavailable(); !why.empty()) {
      GTEST_SKIP() << "needs a PostgreSQL server: " << why;
    }
    server_ = std::make_unique<TemporaryPostgres>();
    server_->CreateDatabase("jointdq");
    uri_ = server_->Uri("jointdq");
    dir_ = fs::temp_directory_path() /
           ("jointdq_pg_history_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    server_.reset();
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string ReportDir(const std::string& name) const { return (dir_ / "runs" / name).string(); }
  std::string Psql(const std::string& sql) const { return server_->Psql("jointdq", sql); }
  // Inspections with what can differ between the stores: same-day order, non-ASCII and
  // bytewise-sorted joint ids, awkward doubles, quotes and newlines in text.
  // Every row has its own recorded_at, so that two stores seeded alike hold the same rows.
  void Seed(HistoryDb& db) const {
    int n = 0;
    const auto record = [&](Inspection in) {
      if (in.recorded_at.empty()) in.recorded_at = "2025-02-01T10:00:" + Two(n++) + ".125Z";
      db.Record(in);
    };
    record(MakeInspection("J1", "2024-03-01", 1.0, ReportDir("a")));
    record(MakeInspection("J1", "2024-06-15", 2.5, ReportDir("b")));
    record(MakeInspection("J2", "2024-04-01", 0.5, ReportDir("c")));
    record(MakeInspection("J1", "2025-01-10", 3.4, ReportDir("d")));
    Inspection late = MakeInspection("J1", "2024-06-15", 2.6, ReportDir("b2"));
    late.recorded_at = "2030-01-01T00:00:00.000Z";
    Inspection early = MakeInspection("J1", "2024-06-15", 0.1 + 0.2, ReportDir("b0"));
    early.recorded_at = "2000-01-01T00:00:00.500Z";
    record(late);
    record(early);
    for (const char* joint : {"J10", "j1", "Ä-Brücke 7", "J 3", "Z"}) {
      Inspection in = MakeInspection(joint, "2024-05-05", 1e-300, ReportDir(joint));
      in.site = "site with 'quotes', \"double\", a\nnewline and ünïcödé";
      in.damage_area_mm2 = 123456.78901234567;
      in.max_depth_mm = 5e-324;
      in.decided_by = "probability";
      in.threshold = 0;
      in.spalls = 2147483647;
      in.report_json = "";
      record(in);
    }
  }
  std::unique_ptr<TemporaryPostgres> server_;
  std::string uri_;
  fs::path dir_;
};

TEST_F(PostgresHistoryTest, RoundTripEqualsSqlite) {
  HistoryDb pg = HistoryDb::Open(uri_, /*create=*/true);
  HistoryDb sqlite = HistoryDb::Open(dir_ / "history.sqlite", /*create=*/true);
  Seed(pg);
  Seed(sqlite);
  EXPECT_EQ(pg.location().string(), uri_);
  EXPECT_EQ(pg.InspectionCount(), 11);
  // Bytewise order, as SQLite sorts: upper case before lower case, UTF-8 last.
  EXPECT_EQ(pg.Joints(),
            (std::vector<std::string>{"J 3", "J1", "J10", "J2", "Z", "j1", "Ä-Brücke 7"}));
  std::vector<std::string> dirs;
  for (const Inspection& r : pg.ForJoint("J1")) dirs.push_back(fs::path(r.report_dir).filename());
  EXPECT_EQ(dirs, (std::vector<std::string>{"a", "b0", "b", "b2", "d"}));
  ExpectSameHistory(pg, sqlite);
  // A row without recorded_at gets the time of Record, in both stores alike.
  const Inspection now = MakeInspection("N", "2025-03-01", 1.0, ReportDir("now"));
  pg.Record(now);
  ASSERT_EQ(pg.ForJoint("N").size(), 1u);
  EXPECT_EQ(pg.ForJoint("N")[0].recorded_at.size(), 24u);
  HistoryDb copy = HistoryDb::Open(dir_ / "copy.sqlite", true);
  copy.Import(pg);
  ExpectSameHistory(HistoryDb::OpenReadOnly(uri_), copy);
}

TEST_F(PostgresHistoryTest, ReRecordingTheSameReportFolderReplacesTheRow) {
  HistoryDb db = HistoryDb::Open(uri_, true);
  Seed(db);
  const int64_t count = db.InspectionCount();
  const int64_t old_id = db.Record(MakeInspection("J2", "2024-04-01", 0.5, ReportDir("c")));
  // The same folder written differently: relative with a trailing slash.
  const fs::path cwd = fs::current_path();
  fs::create_directories(dir_ / "runs");
  fs::current_path(dir_ / "runs");
  const int64_t new_id = db.Record(MakeInspection("J2", "2024-04-02", 0.9, "./c/"));
  fs::current_path(cwd);
  EXPECT_GT(new_id, old_id);  // a new row, as SQLite's DELETE + INSERT gives
  EXPECT_EQ(db.InspectionCount(), count);
  const std::vector<Inspection> j2 = db.ForJoint("J2");
  ASSERT_EQ(j2.size(), 1u);
  EXPECT_EQ(j2[0].date, "2024-04-02");
  EXPECT_DOUBLE_EQ(j2[0].jdi_percent, 0.9);
  EXPECT_EQ(j2[0].report_dir, ReportDir("c"));
  // The same folder for another joint is another inspection.
  db.Record(MakeInspection("J1", "2024-04-02", 1.0, ReportDir("c")));
  EXPECT_EQ(db.InspectionCount(), count + 1);
  EXPECT_EQ(Psql("SELECT count(*) FROM (SELECT joint_id, report_dir FROM inspections GROUP BY "
                 "1, 2 HAVING count(*) > 1) AS d"),
            "0\n");
}

TEST_F(PostgresHistoryTest, InvalidInspectionsAreRefusedBeforeTheDatabase) {
  HistoryDb db = HistoryDb::Open(uri_, true);
  Seed(db);
  Inspection bad = MakeInspection("J1", "2024-02-30", 1.0, ReportDir("x"));
  ExpectInputError([&] { db.Record(bad); }, {"2024-02-30"});
  bad = MakeInspection("J1", "2024-07-01", std::nan(""), ReportDir("x"));
  ExpectInputError([&] { db.Record(bad); }, {"JDI"});
  // What only PostgreSQL refuses (text that is not UTF-8) fails with its one-line reason.
  bad = MakeInspection("J1", "2024-07-01", 1.0, ReportDir("x"));
  bad.site =
      "Stra\xdf"
      "e";
  ExpectInputError([&] { db.Record(bad); }, {uri_, "cannot record the inspection", "UTF8"});
  EXPECT_EQ(db.InspectionCount(), 11);
}

TEST_F(PostgresHistoryTest, TwentyProcessesCreateTheSchemaAtOnce) {
  constexpr int kProcesses = 20;
  int go[2];
  ASSERT_EQ(pipe(go), 0);
  std::vector<pid_t> pids;
  for (int k = 0; k < kProcesses; ++k) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      close(go[1]);
      char c;
      (void)!read(go[0], &c, 1);  // returns when the parent closes its end: all start at once
      try {
        HistoryDb db = HistoryDb::Open(uri_, /*create=*/true);
        db.Record(MakeInspection("P" + std::to_string(k), "2025-01-01", 1.0,
                                 "/reports/p" + std::to_string(k)));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "process %d: %s\n", k, e.what());
        _exit(2);
      }
      _exit(0);
    }
    pids.push_back(pid);
  }
  close(go[0]);
  close(go[1]);
  for (const pid_t pid : pids) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a process failed";
  }
  const HistoryDb db = HistoryDb::OpenReadOnly(uri_);
  EXPECT_EQ(db.InspectionCount(), kProcesses);
  EXPECT_EQ(db.Joints().size(), static_cast<size_t>(kProcesses));
  EXPECT_EQ(Psql("SELECT key || '=' || value FROM jointdq_history_meta ORDER BY key"),
            "application=jointdq-history\nschema_version=1\n");
}

TEST_F(PostgresHistoryTest, ForeignInspectionsTableIsRefusedAndNotModified) {
  Psql("CREATE TABLE inspections (id integer, note text); INSERT INTO inspections VALUES (1, 'x')");
  const std::string before = Psql("SELECT * FROM inspections");
  for (int create = 0; create < 2; ++create) {
    ExpectInputError([&] { (void)HistoryDb::Open(uri_, create != 0); },
                     {uri_, "not a jointdq history database", "it was not modified"});
  }
  ExpectInputError([&] { (void)HistoryDb::OpenReadOnly(uri_); },
                   {"not a jointdq history database"});
  EXPECT_EQ(Psql("SELECT * FROM inspections"), before);
  EXPECT_EQ(Psql("SELECT to_regclass('jointdq_history_meta') IS NULL"), "t\n");
  // A meta table of another application is refused too.
  Psql(
      "DROP TABLE inspections; CREATE TABLE jointdq_history_meta (key text, value text); "
      "INSERT INTO jointdq_history_meta VALUES ('application', 'other')");
  ExpectInputError([&] { (void)HistoryDb::Open(uri_, true); },
                   {"not a jointdq history database", "'other'"});
  EXPECT_EQ(Psql("SELECT to_regclass('inspections') IS NULL"), "t\n");
}

TEST_F(PostgresHistoryTest, NewerSchemaIsRefused) {
  {
    HistoryDb db = HistoryDb::Open(uri_, true);
    Seed(db);
  }
  Psql("UPDATE jointdq_history_meta SET value = '2' WHERE key = 'schema_version'");
  for (int create = 0; create < 2; ++create) {
    ExpectInputError([&] { (void)HistoryDb::Open(uri_, create != 0); },
                     {uri_, "newer jointdq", "version 2", "upgrade"});
  }
  ExpectInputError([&] { (void)HistoryDb::OpenReadOnly(uri_); }, {"newer jointdq"});
  EXPECT_EQ(Psql("SELECT count(*) FROM inspections"), "11\n");
}

// A TCP port on the loopback that accepts connections (the kernel completes them) but never
// answers, like a server behind a dead link.
class SilentListener {
 public:
  SilentListener() {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof addr;
    if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0 ||
        listen(fd_, 16) != 0 || getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      return;
    }
    port_ = ntohs(addr.sin_port);
  }
  ~SilentListener() {
    if (fd_ >= 0) close(fd_);
  }
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TEST_F(PostgresHistoryTest, UnreachableDatabaseFailsFastWithOneLine) {
  const SilentListener silent;
  ASSERT_GT(silent.port(), 0);
  struct Case {
    std::string uri, shown;
    double max_s;
  };
  const std::string no_server = (dir_ / "no_server").string();
  fs::create_directories(no_server);
  const std::string silent_uri =
      "postgresql://jdq:hunter2@127.0.0.1:" + std::to_string(silent.port()) + "/jointdq";
  for (const Case& c : {
           Case{"postgresql:///jointdq?host=" + no_server, "postgresql:///jointdq?host=", 5},
           Case{"postgresql://jdq@127.0.0.1:1/jointdq", "postgresql://jdq@127.0.0.1:1/jointdq", 5},
           // A server that never answers: the default connect_timeout (10 s) ends the wait...
           Case{silent_uri, "postgresql://jdq:***@127.0.0.1:", 15},
           // ...unless the URI sets its own.
           Case{silent_uri + "?connect_timeout=2", "postgresql://jdq:***@127.0.0.1:", 5},
       }) {
    SCOPED_TRACE(c.uri);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string message =
        ExpectInputError([&] { (void)HistoryDb::Open(c.uri, true); },
                         {"cannot connect to the history database " + c.shown});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, c.max_s) << message;
    EXPECT_EQ(message.find("hunter2"), std::string::npos) << message;
  }
}

TEST_F(PostgresHistoryTest, ReadOnlyOpenCreatesNothing) {
  ExpectInputError([&] { (void)HistoryDb::OpenReadOnly(uri_); },
                   {uri_, "no jointdq history in this database"});
  ExpectInputError([&] { (void)HistoryDb::Open(uri_, /*create=*/false); },
                   {"no jointdq history in this database"});
  EXPECT_EQ(Psql("SELECT count(*) FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace "
                 "WHERE n.nspname = 'public'"),
            "0\n");
  {
    HistoryDb db = HistoryDb::Open(uri_, true);
    Seed(db);
  }
  HistoryDb ro = HistoryDb::OpenReadOnly(uri_);
  ExpectInputError([&] { ro.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e"))); },
                   {uri_, "read-only"});
  EXPECT_EQ(ro.InspectionCount(), 11);
}

TEST_F(PostgresHistoryTest, LockedTableGivesAClearError) {
  HistoryDb db = HistoryDb::Open(uri_, true, std::chrono::milliseconds(200));
  Seed(db);
  PGconn* other = PQconnectdb(uri_.c_str());
  ASSERT_EQ(PQstatus(other), CONNECTION_OK) << PQerrorMessage(other);
  PQclear(PQexec(other, "BEGIN; LOCK TABLE inspections IN ACCESS EXCLUSIVE MODE"));
  ExpectInputError([&] { db.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e"))); },
                   {uri_, "locked by another process", "0.2 s"});
  PQclear(PQexec(other, "ROLLBACK"));
  PQfinish(other);
  db.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e")));
  EXPECT_EQ(db.ForJoint("J1").size(), 6u);
}

TEST_F(PostgresHistoryTest, ImportCopiesEveryRowOnceInOneTransaction) {
  const fs::path laptop = dir_ / "laptop.sqlite";
  {
    HistoryDb db = HistoryDb::Open(laptop, true);
    Seed(db);
  }
  HistoryDb pg = HistoryDb::Open(uri_, true);
  pg.Record(MakeInspection("J1", "2024-01-01", 0.2, ReportDir("elsewhere")));  // already there
  ImportCounts c = pg.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.inspections, 11);
  EXPECT_EQ(c.joints, 7);
  EXPECT_EQ(c.added, 11);
  EXPECT_EQ(c.replaced, 0);
  EXPECT_EQ(c.kept, 0);
  EXPECT_EQ(pg.InspectionCount(), 12);
  // Importing again adds nothing.
  c = pg.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.added, 0);
  EXPECT_EQ(c.replaced, 0);
  EXPECT_EQ(c.kept, 11);
  EXPECT_EQ(pg.InspectionCount(), 12);
  // A later re-run on the laptop replaces the shared copy; a later one on the server stays.
  {
    HistoryDb db = HistoryDb::Open(laptop, false);
    db.Record(MakeInspection("J2", "2024-04-01", 0.7, ReportDir("c")));
  }
  pg.Record(MakeInspection("J10", "2024-05-06", 1.5, ReportDir("J10")));
  c = pg.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.replaced, 1);
  EXPECT_EQ(c.kept, 10);
  EXPECT_DOUBLE_EQ(pg.ForJoint("J2")[0].jdi_percent, 0.7);
  EXPECT_DOUBLE_EQ(pg.ForJoint("J10")[0].jdi_percent, 1.5);
  EXPECT_EQ(pg.InspectionCount(), 12);

  // All or nothing: a row PostgreSQL refuses (not UTF-8) leaves the target as it was.
  {
    HistoryDb db = HistoryDb::Open(laptop, false);
    Inspection latin1 = MakeInspection("J9", "2024-09-09", 1.0, ReportDir("latin1"));
    latin1.site =
        "Stra\xdf"
        "e";
    db.Record(latin1);
    db.Record(MakeInspection("J8", "2024-09-09", 1.0, ReportDir("j8")));
  }
  ExpectInputError([&] { (void)pg.Import(HistoryDb::OpenReadOnly(laptop)); },
                   {uri_, "cannot import the inspections", "UTF8"});
  EXPECT_EQ(pg.InspectionCount(), 12);
  EXPECT_TRUE(pg.ForJoint("J8").empty());

  // And back: any store into any store.
  HistoryDb back = HistoryDb::Open(dir_ / "back.sqlite", true);
  c = back.Import(pg);
  EXPECT_EQ(c.added, 12);
  ExpectSameHistory(back, pg);
}

// `jointdq history` on the PostgreSQL store, as a user runs it.
TEST_F(PostgresHistoryTest, CommandLineImportsListsAndPrints) {
  const fs::path laptop = dir_ / "laptop.sqlite";
  {
    HistoryDb db = HistoryDb::Open(laptop, true);
    Seed(db);
  }
  const std::string jointdq = std::string(JOINTDQ_EXE) + " history ";
  const std::string db = " --db '" + uri_ + "'";
  testing::CommandResult r =
      testing::RunCommand(jointdq + "--import '" + laptop.string() + "'" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("imported 11 inspections of 7 joints"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("11 new, 0 replaced"), std::string::npos) << r.output;
  r = testing::RunCommand(jointdq + "--import '" + laptop.string() + "'" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 new, 0 replaced an earlier copy, 11 kept"), std::string::npos)
      << r.output;

  r = testing::RunCommand(jointdq + "--list" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("7 joints in " + uri_), std::string::npos) << r.output;
  const fs::path json = dir_ / "j1.json";
  r = testing::RunCommand(jointdq + "J1 --no-plot --json '" + json.string() + "'" + db);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("5 inspections in " + uri_), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["database"], uri_);
  EXPECT_EQ(j["inspections"].size(), 5u);

  // A password in the URI works, is never printed, and draws one warning.
  const std::string with_password =
      "postgresql://postgres:hunter2@/jointdq?host=" + server_->dir().string() + "&port=5432";
  r = testing::RunCommand(jointdq + "--list --db '" + with_password + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("hunter2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("~/.pgpass"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("postgresql://postgres:***@/jointdq"), std::string::npos) << r.output;

  // Errors: one line, exit 1, the password masked.
  r = testing::RunCommand(jointdq + "J1 --db 'postgresql://jdq:hunter2@127.0.0.1:1/x'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output.find("hunter2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cannot connect to the history database postgresql://jdq:***@"),
            std::string::npos)
      << r.output;
  r = testing::RunCommand(jointdq + "J1 --import '" + laptop.string() + "'" + db);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--import copies a whole history"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace jointdq::history

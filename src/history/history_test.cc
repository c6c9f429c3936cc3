#include "history/history.h"
#include "history/inspection_testing.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace jointdq::history {
namespace {

namespace fs = std::filesystem;
using history_testing::MakeInspection;

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// Runs SQL on a database with plain SQLite, as another program would.
void RawExec(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(h);
}

// Expects `f` to throw InputError whose message contains each of `parts`.
template <typename F>
void ExpectInputError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    for (const std::string& p : parts) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
    }
  }
}

class HistoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_history_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "sub" / "history.sqlite";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string ReportDir(const std::string& name) const { return (dir_ / "runs" / name).string(); }
  // Three inspections of J1 and one of J2.
  void Seed(HistoryDb& db) const {
    db.Record(MakeInspection("J1", "2024-03-01", 1.0, ReportDir("a")));
    db.Record(MakeInspection("J1", "2024-06-15", 2.5, ReportDir("b")));
    db.Record(MakeInspection("J2", "2024-04-01", 0.5, ReportDir("c")));
    db.Record(MakeInspection("J1", "2025-01-10", 3.4, ReportDir("d")));
  }
  fs::path dir_, db_;
};

TEST_F(HistoryTest, RecordsAndReadsBackEveryField) {
  HistoryDb db = HistoryDb::Open(db_, /*create=*/true);
  ASSERT_TRUE(fs::exists(db_));
  Inspection in = MakeInspection("I-57 NB km 12.4 J17", "2024-05-31", 2.4, ReportDir("r1"));
  in.acceptable = true;
  in.decided_by = "probability";
  in.threshold = 210;
  in.spalls = 3;
  in.max_depth_mm = 7.25;
  const int64_t id = db.Record(in);
  EXPECT_GT(id, 0);

  const std::vector<Inspection> back = db.ForJoint(in.joint_id);
  ASSERT_EQ(back.size(), 1u);
  const Inspection& r = back[0];
  EXPECT_EQ(r.joint_id, in.joint_id);
  EXPECT_EQ(r.site, in.site);
  EXPECT_EQ(r.date, in.date);
  EXPECT_EQ(r.report_dir, in.report_dir);
  EXPECT_EQ(r.input, in.input);
  EXPECT_DOUBLE_EQ(r.jdi_percent, in.jdi_percent);
  EXPECT_DOUBLE_EQ(r.damage_area_mm2, in.damage_area_mm2);
  EXPECT_EQ(r.acceptable, in.acceptable);
  EXPECT_EQ(r.decided_by, "probability");
  EXPECT_EQ(r.threshold, 210);
  EXPECT_EQ(r.spalls, 3);
  EXPECT_DOUBLE_EQ(r.max_depth_mm, 7.25);
  EXPECT_EQ(r.report_json, in.report_json);
  // recorded_at was set to a UTC timestamp.
  ASSERT_EQ(r.recorded_at.size(), 24u) << r.recorded_at;
  EXPECT_EQ(r.recorded_at[10], 'T');
  EXPECT_EQ(r.recorded_at.back(), 'Z');

  // Still there after closing and reopening, also read-only.
  const HistoryDb again = HistoryDb::OpenReadOnly(db_);
  EXPECT_EQ(again.ForJoint(in.joint_id).size(), 1u);
  EXPECT_TRUE(again.ForJoint("no such joint").empty());
}

TEST_F(HistoryTest, OrdersByDateThenRecordedAt) {
  HistoryDb db = HistoryDb::Open(db_, true);
  Seed(db);
  Inspection same_day_late = MakeInspection("J1", "2024-06-15", 2.6, ReportDir("b2"));
  same_day_late.recorded_at = "2030-01-01T00:00:00Z";
  Inspection same_day_early = MakeInspection("J1", "2024-06-15", 2.4, ReportDir("b0"));
  same_day_early.recorded_at = "2000-01-01T00:00:00.5Z";
  db.Record(same_day_late);
  db.Record(same_day_early);

  const auto j1 = db.ForJoint("J1");
  ASSERT_EQ(j1.size(), 5u);
  std::vector<std::string> dirs;
  for (const auto& r : j1) dirs.push_back(fs::path(r.report_dir).filename().string());
  EXPECT_EQ(dirs, (std::vector<std::string>{"a", "b0", "b", "b2", "d"}));
  EXPECT_EQ(db.Joints(), (std::vector<std::string>{"J1", "J2"}));
  EXPECT_EQ(db.InspectionCount(), 6);

  const auto summaries = db.JointSummaries();
  ASSERT_EQ(summaries.size(), 2u);
  EXPECT_EQ(summaries[0].joint_id, "J1");
  EXPECT_EQ(summaries[0].inspections, 5);
  EXPECT_EQ(summaries[0].first_date, "2024-03-01");
  EXPECT_EQ(summaries[0].last_date, "2025-01-10");
  EXPECT_DOUBLE_EQ(summaries[0].latest_jdi_percent, 3.4);
  EXPECT_FALSE(summaries[0].latest_acceptable);
  EXPECT_EQ(summaries[1].inspections, 1);
}

TEST_F(HistoryTest, ReRecordingTheSameReportFolderReplacesTheRow) {
  HistoryDb db = HistoryDb::Open(db_, true);
  Seed(db);
  const fs::path b = ReportDir("b");
  // The same folder, written differently: relative with a trailing slash.
  const fs::path cwd = fs::current_path();
  fs::create_directories(b.parent_path());
  fs::current_path(b.parent_path());
  Inspection rerun = MakeInspection("J1", "2024-06-16", 2.9, "./b/");
  db.Record(rerun);
  fs::current_path(cwd);

  const auto j1 = db.ForJoint("J1");
  ASSERT_EQ(j1.size(), 3u);
  EXPECT_EQ(j1[1].date, "2024-06-16");
  EXPECT_DOUBLE_EQ(j1[1].jdi_percent, 2.9);
  EXPECT_EQ(j1[1].report_dir, b.string());
  // The same folder for another joint is another inspection.
  db.Record(MakeInspection("J2", "2024-06-16", 1.0, b.string()));
  EXPECT_EQ(db.ForJoint("J2").size(), 2u);
  EXPECT_EQ(db.InspectionCount(), 5);
}

TEST(InspectionDateTest, AcceptsOnlyRealCalendarDates) {
  for (const char* ok : {"2024-02-29", "2023-12-31", "2000-01-01", "1999-07-04"}) {
    EXPECT_NO_THROW(ValidateInspectionDate(ok)) << ok;
  }
  for (const char* bad : {"", "2023-02-29", "2024-13-01", "2024-00-10", "2024-04-31", "2024-1-01",
                          "24-01-01", "2024/01/01", "2024-01-01x", " 2024-01-01", "abcd-ef-gh",
                          "1899-12-31", "2024-01-1", "+024-01-01"}) {
    ExpectInputError([&] { ValidateInspectionDate(bad); },
                     {"'" + std::string(bad) + "'", "YYYY-MM-DD"});
  }
}

TEST_F(HistoryTest, InvalidInspectionsAreRefusedAndNothingIsWritten) {
  HistoryDb db = HistoryDb::Open(db_, true);
  Seed(db);
  const std::string before = ReadBytes(db_);
  const Inspection good = MakeInspection("J1", "2024-07-01", 1.0, ReportDir("x"));
  std::vector<std::pair<Inspection, std::string>> cases;
  auto bad = [&](auto change, const std::string& message) {
    Inspection in = good;
    change(in);
    cases.emplace_back(in, message);
  };
  bad([](Inspection& i) { i.date = "2024-02-30"; }, "2024-02-30");
  bad([](Inspection& i) { i.joint_id = ""; }, "joint id is empty");
  bad([](Inspection& i) { i.joint_id = "J\n1"; }, "control character");
  bad([](Inspection& i) { i.joint_id = " J1"; }, "space");
  bad([](Inspection& i) { i.report_dir = ""; }, "report folder");
  bad([](Inspection& i) { i.jdi_percent = std::nan(""); }, "JDI");
  bad([](Inspection& i) { i.damage_area_mm2 = -1; }, "damage area");
  bad([](Inspection& i) { i.max_depth_mm = INFINITY; }, "max depth");
  bad([](Inspection& i) { i.decided_by = "blue"; }, "decided_by");
  bad([](Inspection& i) { i.threshold = 256; }, "threshold");
  bad([](Inspection& i) { i.spalls = -1; }, "spalls");
  bad([](Inspection& i) { i.report_json = "{not json"; }, "not valid JSON");
  bad([](Inspection& i) { i.recorded_at = "2024-07-01 10:00:00"; }, "recorded_at");
  bad([](Inspection& i) { i.recorded_at = "2024-07-01T25:00:00Z"; }, "recorded_at");
  for (const auto& [in, message] : cases) {
    ExpectInputError([&] { db.Record(in); }, {message});
  }
  EXPECT_EQ(db.InspectionCount(), 4);
  EXPECT_EQ(ReadBytes(db_), before);
}

class EnvGuard {
 public:
  explicit EnvGuard(const char* name) : name_(name) {
    if (const char* v = std::getenv(name)) old_ = v;
  }
  ~EnvGuard() {
    if (old_) {
      setenv(name_, old_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(DefaultHistoryDbPathTest, FollowsXdgDataHomeThenHome) {
  EnvGuard xdg("XDG_DATA_HOME"), home("HOME");
  setenv("XDG_DATA_HOME", "/data/xdg", 1);
  setenv("HOME", "/home/inspector", 1);
  EXPECT_EQ(DefaultHistoryDbPath(), fs::path("/data/xdg/jointdq/history.sqlite"));
  setenv("XDG_DATA_HOME", "relative/ignored", 1);  // the XDG spec: relative paths are invalid
  EXPECT_EQ(DefaultHistoryDbPath(),
            fs::path("/home/inspector/.local/share/jointdq/history.sqlite"));
  unsetenv("XDG_DATA_HOME");
  EXPECT_EQ(DefaultHistoryDbPath(),
            fs::path("/home/inspector/.local/share/jointdq/history.sqlite"));
  setenv("XDG_DATA_HOME", "", 1);
  EXPECT_EQ(DefaultHistoryDbPath(),
            fs::path("/home/inspector/.local/share/jointdq/history.sqlite"));
  unsetenv("XDG_DATA_HOME");
  unsetenv("HOME");
  ExpectInputError([] { (void)DefaultHistoryDbPath(); }, {"XDG_DATA_HOME", "HOME", "--db"});
}

TEST_F(HistoryTest, CreatesOnlyWhenAsked) {
  ExpectInputError([&] { HistoryDb::Open(db_, false); }, {db_.string(), "no history database"});
  ExpectInputError([&] { HistoryDb::OpenReadOnly(db_); }, {db_.string(), "no history database"});
  EXPECT_FALSE(fs::exists(db_));
  EXPECT_FALSE(fs::exists(db_.parent_path()));
  // An empty file (e.g. made by touch) becomes a history when creating.
  fs::create_directories(db_.parent_path());
  WriteBytes(db_, "");
  ExpectInputError([&] { HistoryDb::OpenReadOnly(db_); }, {"empty"});
  HistoryDb db = HistoryDb::Open(db_, true);
  db.Record(MakeInspection("J1", "2024-03-01", 1.0, ReportDir("a")));
  EXPECT_EQ(HistoryDb::OpenReadOnly(db_).InspectionCount(), 1);
}

TEST_F(HistoryTest, ForeignFilesAreRefusedAndNeverModified) {
  fs::create_directories(db_.parent_path());
  const fs::path text = dir_ / "notes.txt";
  WriteBytes(text, "joint J1 looked fine\n");
  const fs::path png = dir_ / "photo.png";
  // The PNG signature and an IHDR chunk start.
  WriteBytes(png, std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10\0\0\0\x10\x08\x02", 24) +
                      std::string(200, '\0'));
  const fs::path other = dir_ / "other.sqlite";
  RawExec(other,
          "CREATE TABLE parts (id INTEGER PRIMARY KEY, name TEXT); "
          "INSERT INTO parts (name) VALUES ('bolt');");
  const fs::path other_with_table = dir_ / "other2.sqlite";
  RawExec(other_with_table,
          "CREATE TABLE inspections (id INTEGER PRIMARY KEY, joint_id TEXT, note TEXT);");
  const fs::path truncated = dir_ / "truncated.sqlite";
  WriteBytes(truncated, std::string("SQLite format 3\0", 16) + "abc");
  const fs::path folder = dir_ / "a_folder";
  fs::create_directories(folder);

  struct Case {
    fs::path path;
    std::string message;
  };
  for (const Case& c : {Case{text, "not an SQLite"}, Case{png, "not an SQLite"},
                        Case{other, "not a jointdq history database"},
                        Case{other_with_table, "not a jointdq history database"},
                        Case{truncated, "corrupt"}, Case{folder, "is a folder"}}) {
    SCOPED_TRACE(c.path.string());
    const std::string before = fs::is_regular_file(c.path) ? ReadBytes(c.path) : "";
    const auto mtime = fs::last_write_time(c.path);
    ExpectInputError([&] { HistoryDb::Open(c.path, true); }, {c.path.string(), c.message});
    ExpectInputError([&] { HistoryDb::Open(c.path, false); }, {c.path.string(), c.message});
    ExpectInputError([&] { HistoryDb::OpenReadOnly(c.path); }, {c.path.string(), c.message});
    if (fs::is_regular_file(c.path)) {
      EXPECT_EQ(ReadBytes(c.path), before);
    }
    EXPECT_EQ(fs::last_write_time(c.path), mtime);
    EXPECT_FALSE(fs::exists(c.path.string() + "-journal"));
    EXPECT_FALSE(fs::exists(c.path.string() + "-wal"));
  }
}

TEST_F(HistoryTest, NewerSchemaIsRefused) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    Seed(db);
  }
  RawExec(db_, "PRAGMA user_version = 2");
  const std::string before = ReadBytes(db_);
  for (int create = 0; create < 2; ++create) {
    ExpectInputError([&] { HistoryDb::Open(db_, create != 0); },
                     {db_.string(), "newer jointdq", "version 2", "upgrade"});
  }
  ExpectInputError([&] { HistoryDb::OpenReadOnly(db_); }, {"newer jointdq"});
  EXPECT_EQ(ReadBytes(db_), before);
}

TEST_F(HistoryTest, CorruptDatabaseIsReportedClearly) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    for (int i = 0; i < 40; ++i) {
      Inspection in = MakeInspection("J1", "2024-03-01", 1.0, ReportDir(std::to_string(i)));
      in.report_json = "\"" + std::string(3000, 'x') + "\"";
      db.Record(in);
    }
  }
  std::string bytes = ReadBytes(db_);
  ASSERT_GT(bytes.size(), 8 * 4096u);
  // Scribble over every page but the first (the header and schema stay readable).
  for (size_t i = 4096; i < bytes.size(); i += 7) bytes[i] = static_cast<char>(0xA5 ^ i);
  WriteBytes(db_, bytes);
  ExpectInputError([&] { HistoryDb::Open(db_, true); }, {db_.string(), "corrupt"});
  ExpectInputError([&] { HistoryDb::OpenReadOnly(db_); }, {db_.string(), "corrupt"});
  EXPECT_EQ(ReadBytes(db_), bytes);
}

TEST_F(HistoryTest, LockedDatabaseGivesAClearError) {
  HistoryDb db = HistoryDb::Open(db_, true, std::chrono::milliseconds(200));
  Seed(db);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db_.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  ExpectInputError([&] { db.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e"))); },
                   {db_.string(), "locked by another process", "0.2 s"});
  EXPECT_EQ(db.ForJoint("J1").size(), 3u);  // reading still works
  ASSERT_EQ(sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  db.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e")));
  EXPECT_EQ(db.ForJoint("J1").size(), 4u);
}

TEST_F(HistoryTest, ReadOnlyHistoryCannotRecord) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    Seed(db);
  }
  HistoryDb ro = HistoryDb::OpenReadOnly(db_);
  ExpectInputError([&] { ro.Record(MakeInspection("J1", "2025-02-01", 1.0, ReportDir("e"))); },
                   {db_.string(), "read-only"});
  if (geteuid() == 0) GTEST_SKIP() << "file permissions do not bind root";
  fs::permissions(db_, fs::perms::owner_read | fs::perms::group_read);
  ExpectInputError([&] { HistoryDb::Open(db_, true); }, {db_.string(), "read-only"});
  EXPECT_EQ(HistoryDb::OpenReadOnly(db_).InspectionCount(), 4);
}

TEST_F(HistoryTest, FailureInsideTheTransactionRollsBackTheReplacement) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    Seed(db);
  }
  // A trigger that fails the INSERT after Record's DELETE of the row it replaces.
  RawExec(db_,
          "CREATE TRIGGER fail_boom BEFORE INSERT ON inspections WHEN NEW.site = 'boom' "
          "BEGIN SELECT RAISE(ABORT, 'simulated failure'); END;");
  HistoryDb db = HistoryDb::Open(db_, false);
  Inspection rerun = MakeInspection("J1", "2024-06-16", 9.9, ReportDir("b"));
  rerun.site = "boom";
  ExpectInputError([&] { db.Record(rerun); }, {db_.string(), "simulated failure"});
  const auto j1 = db.ForJoint("J1");
  ASSERT_EQ(j1.size(), 3u);
  EXPECT_EQ(j1[1].date, "2024-06-15");  // the earlier row of report folder b is intact
  EXPECT_DOUBLE_EQ(j1[1].jdi_percent, 2.5);
  rerun.site = "fine";
  db.Record(rerun);  // the connection is usable again
  EXPECT_DOUBLE_EQ(db.ForJoint("J1")[1].jdi_percent, 9.9);
}

TEST_F(HistoryTest, ImportCopiesEveryRowOnceAndKeepsLaterRecordings) {
  const fs::path laptop = dir_ / "laptop.sqlite";
  {
    HistoryDb db = HistoryDb::Open(laptop, true);
    Seed(db);
  }
  HistoryDb target = HistoryDb::Open(db_, true);
  ImportCounts c = target.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.inspections, 4);
  EXPECT_EQ(c.joints, 2);
  EXPECT_EQ(c.added, 4);
  EXPECT_EQ(c.replaced + c.kept, 0);
  const auto j1 = target.ForJoint("J1"), laptop_j1 = HistoryDb::OpenReadOnly(laptop).ForJoint("J1");
  ASSERT_EQ(j1.size(), 3u);
  for (size_t i = 0; i < j1.size(); ++i) {
    EXPECT_EQ(j1[i].recorded_at, laptop_j1[i].recorded_at);  // copied, not re-stamped
    EXPECT_EQ(j1[i].report_dir, laptop_j1[i].report_dir);
  }
  // Again: nothing added.
  c = target.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.added, 0);
  EXPECT_EQ(c.kept, 4);
  EXPECT_EQ(target.InspectionCount(), 4);
  // A re-run on the laptop replaces; a later re-run in the target is kept.
  HistoryDb::Open(laptop, false).Record(MakeInspection("J2", "2024-04-02", 0.8, ReportDir("c")));
  target.Record(MakeInspection("J1", "2024-03-02", 1.1, ReportDir("a")));
  c = target.Import(HistoryDb::OpenReadOnly(laptop));
  EXPECT_EQ(c.replaced, 1);
  EXPECT_EQ(c.kept, 3);
  EXPECT_DOUBLE_EQ(target.ForJoint("J2")[0].jdi_percent, 0.8);
  EXPECT_DOUBLE_EQ(target.ForJoint("J1")[0].jdi_percent, 1.1);
  EXPECT_EQ(target.InspectionCount(), 4);
  // A read-only target refuses.
  ExpectInputError([&] { (void)HistoryDb::OpenReadOnly(db_).Import(target); }, {"read-only"});
}

// The child's exit status: the signal that killed it, or 0.
int WaitForSignal(pid_t pid) {
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return WIFSIGNALED(status) ? WTERMSIG(status) : 0;
}

TEST_F(HistoryTest, ProcessKilledInsideRecordLosesNothing) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    Seed(db);
  }
  const std::string before = ReadBytes(db_);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // The child dies by SIGXFSZ as soon as SQLite writes past the file size limit, in the middle
    // of Record's transaction (a 16 MB report spills from the page cache long before COMMIT).
    rlimit no_core{0, 0};
    setrlimit(RLIMIT_CORE, &no_core);
    const rlim_t limit = static_cast<rlim_t>(before.size()) + 256 * 1024;
    rlimit fsize{limit, limit};
    setrlimit(RLIMIT_FSIZE, &fsize);
    try {
      HistoryDb db = HistoryDb::Open(db_, false);
      Inspection big = MakeInspection("J1", "2025-03-01", 5.0, ReportDir("big"));
      big.report_json = "\"" + std::string(16 << 20, 'r') + "\"";
      db.Record(big);
    } catch (...) {
      _exit(2);
    }
    _exit(0);
  }
  EXPECT_EQ(WaitForSignal(pid), SIGXFSZ);

  HistoryDb db = HistoryDb::Open(db_, false);
  EXPECT_EQ(db.ForJoint("J1").size(), 3u);
  EXPECT_EQ(db.InspectionCount(), 4);
  db.Record(MakeInspection("J1", "2025-03-01", 3.0, ReportDir("e")));
  EXPECT_EQ(db.ForJoint("J1").size(), 4u);
}

TEST_F(HistoryTest, CrashWithAHalfWrittenDatabaseFileIsRolledBack) {
  {
    HistoryDb db = HistoryDb::Open(db_, true);
    Seed(db);
  }
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Another writer with a tiny page cache: its uncommitted pages reach the database file,
    // then it dies before COMMIT, leaving a hot journal.
    sqlite3* h = nullptr;
    if (sqlite3_open(db_.c_str(), &h) != SQLITE_OK) _exit(3);
    sqlite3_exec(h, "PRAGMA cache_size = 2; BEGIN IMMEDIATE;", nullptr, nullptr, nullptr);
    for (int i = 0; i < 200; ++i) {
      const std::string sql =
          "UPDATE inspections SET jdi_percent = 99, report_json = '\"" + std::string(4000, 'z') +
          "\"'; INSERT INTO inspections SELECT NULL, joint_id, site, date, recorded_at, "
          "report_dir || '/" +
          std::to_string(i) +
          "', input, jdi_percent, damage_area_mm2, acceptable, decided_by, threshold, spalls, "
          "max_depth_mm, report_json FROM inspections WHERE id = 1;";
      sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr);
    }
    _exit(0);  // no COMMIT, no close
  }
  EXPECT_EQ(WaitForSignal(pid), 0);
  ASSERT_TRUE(fs::exists(db_.string() + "-journal")) << "the child left no hot journal";

  // Reading first (read-only), then writing: both see exactly the committed history.
  {
    const HistoryDb ro = HistoryDb::OpenReadOnly(db_);
    EXPECT_EQ(ro.InspectionCount(), 4);
  }
  HistoryDb db = HistoryDb::Open(db_, false);
  const auto j1 = db.ForJoint("J1");
  ASSERT_EQ(j1.size(), 3u);
  EXPECT_DOUBLE_EQ(j1[0].jdi_percent, 1.0);
  EXPECT_DOUBLE_EQ(j1[2].jdi_percent, 3.4);
  db.Record(MakeInspection("J1", "2025-03-01", 3.0, ReportDir("e")));
  EXPECT_EQ(db.InspectionCount(), 5);
}

// 100 writers killed with SIGKILL at random moments (after each one's first inspection), each
// while recording inspections as fast as it can: after every kill the database passes SQLite's own
// integrity check, and every inspection whose Record had returned (the writer reports it through a
// pipe) is there.
TEST_F(HistoryTest, HundredKilledWritersLoseNoReportedInspection) {
  { HistoryDb db = HistoryDb::Open(db_, true); }
  std::mt19937 rng(33);
  std::vector<std::set<std::string>> reported(100);
  for (int k = 0; k < 100; ++k) {
    int pipe_fd[2];
    ASSERT_EQ(pipe(pipe_fd), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      close(pipe_fd[0]);
      try {
        HistoryDb db = HistoryDb::Open(db_, false);
        for (int i = 0;; ++i) {
          const std::string dir = "/reports/k" + std::to_string(k) + "/" + std::to_string(i);
          db.Record(MakeInspection("K" + std::to_string(k), "2025-05-01", 1.5, dir));
          const std::string line = dir + "\n";
          if (write(pipe_fd[1], line.data(), line.size()) < 0) _exit(4);
        }
      } catch (...) {
        _exit(2);
      }
    }
    close(pipe_fd[1]);
    // The kill lands at a random moment after the writer's first inspection: on a loaded
    // machine a fixed delay can end a writer before it opened the database.
    std::string text;
    char buf[4096];
    while (text.find('\n') == std::string::npos) {
      const ssize_t n = read(pipe_fd[0], buf, sizeof buf);
      if (n <= 0) break;  // the writer failed: its exit status below says so
      text.append(buf, n);
    }
    usleep(static_cast<useconds_t>(2000 + rng() % 40000));
    kill(pid, SIGKILL);
    EXPECT_EQ(WaitForSignal(pid), SIGKILL) << "writer " << k << " ended before it was killed";
    for (ssize_t n; (n = read(pipe_fd[0], buf, sizeof buf)) > 0;) text.append(buf, n);
    close(pipe_fd[0]);
    for (size_t a = 0, b; (b = text.find('\n', a)) != std::string::npos; a = b + 1) {
      reported[k].insert(text.substr(a, b - a));
    }

    // Read-write, as the next jointdq would open it: a hot journal left by the kill is rolled
    // back first.
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open_v2(db_.c_str(), &h, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(h, "PRAGMA integrity_check", -1, &st, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
    EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "ok") << "kill " << k;
    sqlite3_finalize(st);
    sqlite3_close(h);
  }
  const HistoryDb db = HistoryDb::OpenReadOnly(db_);
  size_t total_reported = 0;
  for (int k = 0; k < 100; ++k) {
    std::set<std::string> stored;
    for (const Inspection& in : db.ForJoint("K" + std::to_string(k))) stored.insert(in.report_dir);
    for (const std::string& dir : reported[k]) EXPECT_TRUE(stored.count(dir)) << dir << " lost";
    // At most the one inspection committed between Record's return and the report was unreported.
    EXPECT_LE(stored.size(), reported[k].size() + 1) << "writer " << k;
    total_reported += reported[k].size();
  }
  EXPECT_GE(total_reported, 100u) << "a writer was killed before it wrote anything";
  std::cout << "[ killed 100 writers; " << total_reported << " inspections reported written, "
            << db.InspectionCount() << " stored ]\n";
}

}  // namespace
}  // namespace jointdq::history

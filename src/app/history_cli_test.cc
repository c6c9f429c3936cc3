// End-to-end tests of `jointdq history`: a database seeded through the library, then the binary.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "history/history.h"
#include "history/trend_plot.h"
#include "testing/run_command.h"

namespace {

namespace fs = std::filesystem;

using jointdq::history::HistoryDb;
using jointdq::history::Inspection;
using RunResult = jointdq::testing::CommandResult;

RunResult RunJointdq(const std::string& args, const std::string& prefix = "") {
  return jointdq::testing::RunCommand(prefix + std::string(JOINTDQ_EXE) + " " + args);
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

Inspection At(const std::string& joint, const std::string& date, double jdi, double area,
              const std::string& report_dir) {
  Inspection in;
  in.joint_id = joint;
  in.site = "Route 9";
  in.date = date;
  in.report_dir = report_dir;
  in.input = "/videos/" + date + ".mp4";
  in.jdi_percent = jdi;
  in.damage_area_mm2 = area;
  in.acceptable = jdi < 3;
  in.spalls = 2;
  in.max_depth_mm = 5.5;
  in.report_json = "{}";
  return in;
}

class HistoryCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("jointdq_history_cli_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "history.sqlite";
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Seed(const fs::path& db) const {
    HistoryDb h = HistoryDb::Open(db, true);
    h.Record(At("J1", "2024-06-15", 2.4, 900, (dir_ / "r2").string()));
    h.Record(At("J1", "2024-03-01", 1.2, 450, (dir_ / "r1").string()));
    h.Record(At("J1", "2025-01-10", 3.5, 1312.5, (dir_ / "r3").string()));
    h.Record(At("Route 9/J 17", "2024-04-01", 0.4, 150, (dir_ / "r4").string()));
  }
  // A failing command: non-zero exit, one line naming the problem, nothing written.
  void ExpectFailure(const std::string& args, const std::vector<std::string>& parts) {
    const RunResult r = RunJointdq(args, "cd " + Quote(dir_) + " && ");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    for (const std::string& p : parts) EXPECT_NE(r.output.find(p), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(name == "history.sqlite" || name == "foreign.txt" || name == "shared")
          << "wrote " << name;
    }
  }
  fs::path dir_, db_;
};

TEST_F(HistoryCliTest, HelpExplainsTheCommand) {
  EXPECT_NE(RunJointdq("--help").output.find("history"), std::string::npos);
  const RunResult r = RunJointdq("history --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* s : {"JOINT_ID", "--db", "--plot", "--csv", "--json", "--list"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  }
}

TEST_F(HistoryCliTest, PrintsTheTimeSeriesAndWritesPlotCsvAndJson) {
  Seed(db_);
  const fs::path png = dir_ / "plot.png", csv = dir_ / "j1.csv", json = dir_ / "j1.json";
  const RunResult r = RunJointdq("history J1 --db " + Quote(db_) + " --plot " + Quote(png) +
                                 " --csv " + Quote(csv) + " --json " + Quote(json));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Oldest first, with the changes and the verdicts.
  const size_t a = r.output.find("2024-03-01"), b = r.output.find("2024-06-15"),
               c = r.output.find("2025-01-10");
  ASSERT_NE(a, std::string::npos) << r.output;
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  for (const char* s : {"3 inspections", "+1.20", "+450.0", "NOT ACCEPTABLE", "ACCEPTABLE",
                        "since 2024-06-15 (209 days): JDI +1.10 points, damage +412.5 mm2",
                        "verdict now NOT ACCEPTABLE", "r3"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  }
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, jointdq::history::kTrendPlotWidth);
  EXPECT_EQ(img.rows, jointdq::history::kTrendPlotHeight);

  const std::string csv_text = ReadBytes(csv);
  EXPECT_EQ(std::count(csv_text.begin(), csv_text.end(), '\n'), 4) << csv_text;
  EXPECT_EQ(csv_text.rfind("joint_id,site,date,", 0), 0u);
  EXPECT_NE(csv_text.find("J1,Route 9,2025-01-10,"), std::string::npos) << csv_text;

  const nlohmann::json j = nlohmann::json::parse(ReadBytes(json));
  EXPECT_EQ(j["schema"], "jointdq.history/1");
  EXPECT_EQ(j["joint_id"], "J1");
  ASSERT_EQ(j["inspections"].size(), 3u);
  EXPECT_EQ(j["inspections"][0]["date"], "2024-03-01");
  EXPECT_DOUBLE_EQ(j["inspections"][2]["jdi_percent"].get<double>(), 3.5);
  EXPECT_FALSE(j["inspections"][2]["acceptable"].get<bool>());
}

TEST_F(HistoryCliTest, DefaultPlotNameAndDefaultDatabase) {
  const fs::path xdg = dir_ / "xdg";
  Seed(xdg / "jointdq" / "history.sqlite");
  const RunResult r = RunJointdq("history 'Route 9/J 17'",
                                 "cd " + Quote(dir_) + " && XDG_DATA_HOME=" + Quote(xdg) + " ");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 inspection in"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "Route_9_J_17-trend.png"));
  // --no-plot writes nothing.
  fs::remove(dir_ / "Route_9_J_17-trend.png");
  const RunResult q = RunJointdq("history J1 --no-plot",
                                 "cd " + Quote(dir_) + " && XDG_DATA_HOME=" + Quote(xdg) + " ");
  ASSERT_EQ(q.exit_code, 0) << q.output;
  EXPECT_FALSE(fs::exists(dir_ / "J1-trend.png"));
}

TEST_F(HistoryCliTest, ListsJoints) {
  Seed(db_);
  const RunResult r = RunJointdq("history --list --db " + Quote(db_));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 joints"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Route 9/J 17"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2025-01-10"), std::string::npos) << r.output;
}

TEST_F(HistoryCliTest, UnknownJointListsTheKnownOnes) {
  Seed(db_);
  ExpectFailure("history J9 --db " + Quote(db_),
                {"joint 'J9' has no inspections", "known joints: J1, Route 9/J 17"});
}

TEST_F(HistoryCliTest, BadDatabasesAreRefusedUntouched) {
  ExpectFailure("history J1 --db " + Quote(db_), {db_.string(), "no history database"});
  EXPECT_FALSE(fs::exists(db_));
  std::ofstream(dir_ / "foreign.txt") << "not a database\n";
  ExpectFailure("history J1 --db " + Quote(dir_ / "foreign.txt"), {"foreign.txt", "not an SQLite"});
  EXPECT_EQ(ReadBytes(dir_ / "foreign.txt"), "not a database\n");
  ExpectFailure("history --list --db " + Quote(dir_ / "foreign.txt"), {"not an SQLite"});
  // A history from a newer jointdq.
  Seed(db_);
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db_.c_str(), &h), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(h, "PRAGMA user_version = 7", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
  const std::string before = ReadBytes(db_);
  ExpectFailure("history J1 --db " + Quote(db_), {"newer jointdq", "version 7"});
  EXPECT_EQ(ReadBytes(db_), before);
  ExpectFailure("history J1 --db " + Quote(dir_), {"is a folder"});
}

TEST_F(HistoryCliTest, ImportsAnotherHistoryOnce) {
  Seed(db_);
  const fs::path shared = dir_ / "shared" / "history.sqlite";
  const std::string import = "history --import " + Quote(db_) + " --db " + Quote(shared);
  RunResult r = RunJointdq(import);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("imported 4 inspections of 2 joints from " + db_.string() + " into " +
                          shared.string()),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("4 new, 0 replaced"), std::string::npos) << r.output;
  r = RunJointdq(import);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 new, 0 replaced an earlier copy, 4 kept"), std::string::npos)
      << r.output;
  EXPECT_EQ(HistoryDb::OpenReadOnly(shared).InspectionCount(), 4);
  // The same file, and options that belong to the other forms, are refused.
  ExpectFailure("history --import " + Quote(db_) + " --db " + Quote(db_), {"--db history itself"});
  ExpectFailure(import + " J1", {"--import copies a whole history"});
  ExpectFailure(import + " --list", {"--import copies a whole history"});
  ExpectFailure("history --import '' --db " + Quote(shared), {"--import", "empty"});
  ExpectFailure("history --import " + Quote(dir_ / "missing.sqlite") + " --db " + Quote(shared),
                {"missing.sqlite", "no history database"});
  // A joint called "import" is still a JOINT_ID.
  ExpectFailure("history import --db " + Quote(db_), {"joint 'import' has no inspections"});
}

TEST_F(HistoryCliTest, BadOutputsWriteNothing) {
  Seed(db_);
  const std::string db = " --db " + Quote(db_);
  ExpectFailure("history J1" + db + " --plot missing/plot.png --csv out.csv",
                {"missing/plot.png", "does not exist"});
  ExpectFailure("history J1" + db + " --plot plot.jpg --csv out.csv", {"plot.jpg", ".png"});
  ExpectFailure("history J1" + db + " --csv " + Quote(db_), {"would overwrite the history"});
  ExpectFailure("history J1" + db + " --accept-below -1", {"--accept-below"});
  ExpectFailure("history J1 --list" + db, {"either a JOINT_ID or --list"});
  ExpectFailure("history" + db, {"either a JOINT_ID or --list"});
  ExpectFailure("history J1 --db ''", {"path is empty"});
}

}  // namespace

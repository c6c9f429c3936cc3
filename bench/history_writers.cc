// Concurrent writers on the joint history (docs/history.md, "Many writers"): W processes record
// N inspections each (a distinct joint and report folder per inspection, plus R re-records of an
// earlier report folder that must replace its row), all at once, into an SQLite file and into a
// PostgreSQL database. Then checks that exactly W x N rows are there, one per joint and report
// folder, each with its last recorded value, and runs the database's own consistency check
// (SQLite's PRAGMA integrity_check; PostgreSQL's pg_amcheck on the table and its indexes).
// Prints wall time and inspections per second per store; exits 1 when a check fails.
//
//   history_writers [--writers 20] [--per-writer 100] [--rerecords 5]
//                   [--store sqlite|postgresql|both] [--sqlite FILE] [--postgres URI]
//
// Without --postgres a throwaway server is started (src/testing/postgres_server.h).
#include <fmt/core.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "history/history.h"
#include "testing/postgres_server.h"

namespace {

namespace fs = std::filesystem;
using jointdq::history::HistoryDb;
using jointdq::history::HistoryLocation;
using jointdq::history::Inspection;

struct Options {
  int writers = 20;
  int per_writer = 100;
  int rerecords = 5;
  std::string store = "both";
  std::string sqlite;    // empty: a file in a temporary folder
  std::string postgres;  // empty: a throwaway server
};

struct Outcome {
  std::string store;
  double wall_s = 0;
  int64_t records = 0;           // Record calls that returned
  int failed_writers = 0;        // writers that exited with an error
  int64_t rows = 0;              // rows afterwards
  int64_t duplicates = 0;        // (joint, report folder) pairs with more than one row
  int64_t wrong_or_missing = 0;  // inspections absent, or not with their last recorded value
  std::string check;             // the consistency check's verdict
  bool check_ok = false;
};

std::string JointId(int writer, int i) { return fmt::format("W{:02d}-J{:03d}", writer, i); }

// The value a row ends with: re-recorded rows carry +100.
double Jdi(int writer, int i, bool rerecord) {
  return writer + i / 1000.0 + (rerecord ? 100.0 : 0.0);
}

// Which earlier inspection the r-th re-record of a writer repeats.
int RerecordedIndex(const Options& o, int r) { return r * o.per_writer / std::max(1, o.rerecords); }

Inspection MakeInspection(int writer, int i, bool rerecord) {
  Inspection in;
  in.joint_id = JointId(writer, i);
  in.site = "history_writers";
  in.date = "2025-06-01";
  in.report_dir = fmt::format("/bench/w{:02d}/j{:03d}", writer, i);
  in.input = in.report_dir + "/video.mp4";
  in.jdi_percent = Jdi(writer, i, rerecord);
  in.damage_area_mm2 = 37.5 * in.jdi_percent;
  in.acceptable = in.jdi_percent < 3;
  in.spalls = i % 7;
  in.max_depth_mm = 4.5;
  in.report_json = fmt::format(R"({{"schema":"jointdq.report/1","writer":{},"i":{}}})", writer, i);
  return in;
}

// One writer process: opens (creating the schema when needed), waits for `go`, records.
[[noreturn]] void Writer(const Options& o, const HistoryLocation& db, int writer, int ready_fd,
                         int go_fd) {
  int failures = 0;
  bool ready = false;
  try {
    HistoryDb h = HistoryDb::Open(db, /*create=*/true);
    ready = write(ready_fd, "r", 1) == 1;
    char c;
    (void)!read(go_fd, &c, 1);
    int next_rerecord = 0;
    for (int i = 0; i < o.per_writer; ++i) {
      try {
        h.Record(MakeInspection(writer, i, false));
        // Re-record an earlier inspection right after it was first written.
        while (next_rerecord < o.rerecords && RerecordedIndex(o, next_rerecord) <= i) {
          h.Record(MakeInspection(writer, RerecordedIndex(o, next_rerecord), true));
          ++next_rerecord;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "writer %d: %s\n", writer, e.what());
        ++failures;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "writer %d: %s\n", writer, e.what());
    if (!ready) (void)!write(ready_fd, "f", 1);  // the others must not wait for this one
    _exit(2);
  }
  _exit(failures == 0 ? 0 : 1);
}

// Starts the writers, releases them together and waits for all; the wall time of the recording.
double RunWriters(const Options& o, const HistoryLocation& db, Outcome& out) {
  int ready[2], go[2];
  if (pipe(ready) != 0 || pipe(go) != 0) throw std::runtime_error("pipe failed");
  std::vector<pid_t> pids;
  for (int k = 0; k < o.writers; ++k) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      close(ready[0]);
      close(go[1]);
      Writer(o, db, k, ready[1], go[0]);
    }
    pids.push_back(pid);
  }
  close(ready[1]);
  close(go[0]);
  char c;
  for (int k = 0; k < o.writers && read(ready[0], &c, 1) == 1; ++k) {
  }
  const auto t0 = std::chrono::steady_clock::now();
  close(go[1]);  // every writer's read returns: all start now
  for (const pid_t pid : pids) {
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++out.failed_writers;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  close(ready[0]);
  return wall;
}

// Counts rows, duplicates and inspections without their last recorded value.
void VerifyRows(const Options& o, const HistoryLocation& db, Outcome& out) {
  const HistoryDb h = HistoryDb::OpenReadOnly(db);
  out.rows = h.InspectionCount();
  std::map<std::string, std::pair<int64_t, double>> by_joint;  // inspections, latest JDI
  for (const auto& s : h.JointSummaries()) {
    by_joint[s.joint_id] = {s.inspections, s.latest_jdi_percent};
  }
  for (const auto& [joint, summary] : by_joint) out.duplicates += summary.first - 1;
  for (int k = 0; k < o.writers; ++k) {
    std::vector<bool> rerecorded(o.per_writer, false);
    for (int r = 0; r < o.rerecords; ++r) rerecorded[RerecordedIndex(o, r)] = true;
    for (int i = 0; i < o.per_writer; ++i) {
      const auto it = by_joint.find(JointId(k, i));
      if (it == by_joint.end() || it->second.second != Jdi(k, i, rerecorded[i])) {
        ++out.wrong_or_missing;
      }
    }
  }
}

void CheckSqlite(const fs::path& file, Outcome& out) {
  sqlite3* h = nullptr;
  out.check = "PRAGMA integrity_check: ";
  if (sqlite3_open_v2(file.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    out.check += "cannot open";
  } else {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(h, "PRAGMA integrity_check", -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW) {
      out.check += reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
      out.check_ok = out.check.ends_with(": ok");
    }
    sqlite3_finalize(st);
  }
  sqlite3_close(h);
}

void CheckPostgres(const std::string& uri, Outcome& out) {
  // Every table's heap pages and every B-tree index of the database (the catalogs included), each
  // row looked up in each of its indexes from the root.
  const jointdq::testing::CommandResult r = jointdq::testing::RunCommand(
      "'" + (jointdq::testing::TemporaryPostgres::BinDir() / "pg_amcheck").string() +
      "' --no-password --install-missing --heapallindexed --parent-check --rootdescend '" + uri +
      "'");
  out.check_ok = r.exit_code == 0;
  out.check = "pg_amcheck: " + (out.check_ok ? std::string("ok") : r.output);
}

Outcome Measure(const Options& o, const std::string& store, const HistoryLocation& db) {
  Outcome out;
  out.store = store;
  {
    const HistoryDb h = HistoryDb::Open(db, /*create=*/true);
    if (h.InspectionCount() != 0) {
      throw std::runtime_error(db.string() + " already holds inspections; give an empty one");
    }
  }
  out.wall_s = RunWriters(o, db, out);
  out.records = int64_t{o.writers} * (o.per_writer + o.rerecords);
  VerifyRows(o, db, out);
  if (db.is_postgres()) {
    CheckPostgres(db.uri(), out);
  } else {
    CheckSqlite(db.file(), out);
  }
  return out;
}

bool Print(const Options& o, const std::vector<Outcome>& outcomes) {
  const int64_t expected = int64_t{o.writers} * o.per_writer;
  fmt::print("{} writer processes x {} inspections (+{} re-records each), all at once\n", o.writers,
             o.per_writer, o.rerecords);
  fmt::print("{:<11} {:>8} {:>9} {:>13} {:>6} {:>10} {:>15} {:>8}  {}\n", "store", "records",
             "wall s", "inspections/s", "rows", "duplicates", "wrong/missing", "failed",
             "consistency");
  bool ok = true;
  for (const Outcome& r : outcomes) {
    fmt::print("{:<11} {:>8} {:>9.2f} {:>13.0f} {:>6} {:>10} {:>15} {:>8}  {}\n", r.store,
               r.records, r.wall_s, static_cast<double>(r.records) / r.wall_s, r.rows, r.duplicates,
               r.wrong_or_missing, r.failed_writers, r.check);
    ok &= r.rows == expected && r.duplicates == 0 && r.wrong_or_missing == 0 &&
          r.failed_writers == 0 && r.check_ok;
  }
  fmt::print("{}\n", ok ? "all checks passed" : "CHECKS FAILED");
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Concurrent writers on the joint history: SQLite and PostgreSQL"};
  app.add_option("--writers", o.writers, "Writer processes")->check(CLI::Range(1, 200));
  app.add_option("--per-writer", o.per_writer, "Inspections per writer")
      ->check(CLI::Range(1, 100000));
  app.add_option("--rerecords", o.rerecords, "Re-records per writer (must replace)")
      ->check(CLI::Range(0, 1000));
  app.add_option("--store", o.store, "sqlite, postgresql or both")
      ->check(CLI::IsMember({"sqlite", "postgresql", "both"}));
  app.add_option("--sqlite", o.sqlite, "SQLite file (new or empty; default: a temporary one)");
  app.add_option("--postgres", o.postgres,
                 "PostgreSQL URI of an empty database (default: a throwaway server)");
  CLI11_PARSE(app, argc, argv);
  o.rerecords = std::min(o.rerecords, o.per_writer);
  try {
    std::vector<Outcome> outcomes;
    const fs::path tmp =
        fs::temp_directory_path() / ("jointdq_history_writers_" + std::to_string(getpid()));
    fs::create_directories(tmp);
    if (o.store != "postgresql") {
      const fs::path file = o.sqlite.empty() ? tmp / "history.sqlite" : fs::path(o.sqlite);
      outcomes.push_back(Measure(o, "sqlite", file));
    }
    if (o.store != "sqlite") {
      std::unique_ptr<jointdq::testing::TemporaryPostgres> server;
      std::string uri = o.postgres;
      if (uri.empty()) {
        if (const std::string why = jointdq::testing::TemporaryPostgres::Unavailable();
            !why.empty()) {
          throw std::runtime_error(why + "; or give --postgres URI");
        }
        server = std::make_unique<jointdq::testing::TemporaryPostgres>();
        server->CreateDatabase("jointdq");
        uri = server->Uri("jointdq");
      }
      outcomes.push_back(Measure(o, "postgresql", uri));
    }
    fs::remove_all(tmp);
    return Print(o, outcomes) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "history_writers: %s\n", e.what());
    return 2;
  }
}

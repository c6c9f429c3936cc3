// The joint history database: one row per inspection of a joint, in an SQLite file.
//
// `jointdq run --joint-id ID` records each inspection; `jointdq history ID` reads them back as a
// time series. Every write is one SQLite transaction (BEGIN IMMEDIATE ... COMMIT) with a rollback
// journal and synchronous=FULL, so a crash or power loss mid-write leaves the database as it was
// before that write. Files that are not a jointdq history database are refused and never
// modified. The schema is in docs/history.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

struct sqlite3;

namespace jointdq::history {

// One inspection of one joint, as recorded after a run.
struct Inspection {
  std::string joint_id;        // the user's id of the joint, e.g. "I-57 NB km 12.4 J17"
  std::string site;            // free text, may be empty
  std::string date;            // inspection date, YYYY-MM-DD (a real calendar date)
  std::string recorded_at;     // UTC ISO 8601 (YYYY-MM-DDTHH:MM:SS[.fff]Z); Record sets it if empty
  std::string report_dir;      // the report folder; Record stores it absolute and normalised
  std::string input;           // the video or image folder the run measured
  double jdi_percent = 0;      // Joint Damage Index, %
  double damage_area_mm2 = 0;  // damaged surface area, mm2
  bool acceptable = true;      // the run's verdict (JDI below the acceptance limit)
  std::string decided_by = "red";  // which damage decision the run used: "red" or "probability"
  int threshold = 230;             // red threshold t (0-255) of the run
  int spalls = 0;                  // number of damaged regions
  double max_depth_mm = 0;         // deepest damage below the slab surface, mm
  std::string report_json;         // the whole report.json text (empty, or valid JSON)
};

// One line of HistoryDb::JointSummaries().
struct JointSummary {
  std::string joint_id;
  std::string site;  // of the latest inspection
  int64_t inspections = 0;
  std::string first_date, last_date;  // YYYY-MM-DD
  double latest_jdi_percent = 0;
  bool latest_acceptable = true;
};

// $XDG_DATA_HOME/jointdq/history.sqlite when XDG_DATA_HOME is set to an absolute path, else
// $HOME/.local/share/jointdq/history.sqlite. Throws InputError when neither is usable.
[[nodiscard]] std::filesystem::path DefaultHistoryDbPath();

// Throws InputError unless `date` is a real calendar date written YYYY-MM-DD.
void ValidateInspectionDate(const std::string& date);

// Throws InputError unless `joint_id` is 1-200 characters without control characters and
// without leading or trailing spaces.
void ValidateJointId(const std::string& joint_id);

// Checks every field of an inspection as Record does (recorded_at may be empty).
void ValidateInspection(const Inspection& inspection);

// The current UTC time as YYYY-MM-DDTHH:MM:SS.fffZ.
[[nodiscard]] std::string UtcTimestampNow();

// The schema version this jointdq writes and reads (PRAGMA user_version).
inline constexpr int kHistorySchemaVersion = 1;

class HistoryDb {
 public:
  // How long a write waits for another jointdq process that is writing the same database.
  static constexpr std::chrono::milliseconds kDefaultBusyTimeout{10000};

  // Opens `db` for recording. With `create`, a missing file (and its folders) is created with
  // the schema; an empty file is initialised too. Throws InputError naming the file when it is
  // missing (without `create`), a folder, not an SQLite file, an SQLite database that is not a
  // jointdq history, a history written by a newer jointdq, corrupt, read-only, or locked for
  // longer than `busy_timeout`. A refused file is never modified.
  static HistoryDb Open(const std::filesystem::path& db, bool create,
                        std::chrono::milliseconds busy_timeout = kDefaultBusyTimeout);

  // Opens an existing history for reading only (the file may be read-only); same checks.
  static HistoryDb OpenReadOnly(const std::filesystem::path& db,
                                std::chrono::milliseconds busy_timeout = kDefaultBusyTimeout);

  HistoryDb(HistoryDb&&) noexcept;
  HistoryDb& operator=(HistoryDb&&) noexcept;
  ~HistoryDb();

  const std::filesystem::path& path() const { return path_; }

  // Closes the SQLite connection (public so that the implementation can hold one).
  struct Closer {
    void operator()(sqlite3* db) const;
  };

  // Records one inspection in one transaction and returns its row id. An earlier row of the same
  // joint with the same report_dir (a re-run into the same folder) is replaced in that same
  // transaction. Throws InputError for an invalid field (nothing is written) or when the write
  // fails (the transaction is rolled back; earlier inspections are untouched).
  int64_t Record(const Inspection& inspection);

  // All inspections of a joint, oldest first: by date, then recorded_at, then row id.
  [[nodiscard]] std::vector<Inspection> ForJoint(const std::string& joint_id) const;

  // The ids of all joints with at least one inspection, sorted.
  [[nodiscard]] std::vector<std::string> Joints() const;

  // One summary per joint, sorted by joint id.
  [[nodiscard]] std::vector<JointSummary> JointSummaries() const;

  // Total number of inspections of all joints.
  [[nodiscard]] int64_t InspectionCount() const;

 private:
  HistoryDb(std::filesystem::path path, std::unique_ptr<sqlite3, Closer> db);

  std::filesystem::path path_;
  std::unique_ptr<sqlite3, Closer> db_;
  std::chrono::milliseconds busy_timeout_ = kDefaultBusyTimeout;
  bool read_only_ = false;
};

}  // namespace jointdq::history

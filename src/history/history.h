// The joint history database: one row per inspection of a joint, in an SQLite file (the default)
// or in a PostgreSQL database shared by many machines.
//
// `jointdq run --joint-id ID` records each inspection; `jointdq history ID` reads them back as a
// time series. Every write is one transaction: in SQLite BEGIN IMMEDIATE ... COMMIT with a
// rollback journal and synchronous=FULL, so a crash or power loss mid-write leaves the database
// as it was before that write; in PostgreSQL one committed statement (or one transaction for an
// import). Databases that are not a jointdq history are refused and never modified. The schema
// of both stores is in docs/history.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "history/history_location.h"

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

// The schema version this jointdq writes and reads (SQLite: PRAGMA user_version; PostgreSQL:
// schema_version in the table jointdq_history_meta).
inline constexpr int kHistorySchemaVersion = 1;

// Counts of HistoryDb::Import.
struct ImportCounts {
  int64_t inspections = 0;  // read from the source
  int64_t joints = 0;       // distinct joint ids among them
  int64_t added = 0;        // new in the target
  int64_t replaced = 0;     // replaced the target's row of the same joint and report folder
  int64_t kept = 0;         // skipped: the target's row was recorded at the same time or later
};

class HistoryStore;

class HistoryDb {
 public:
  // How long a write waits for another jointdq process that is writing the same database.
  static constexpr std::chrono::milliseconds kDefaultBusyTimeout{10000};

  // Opens `db` for recording. With `create`, a missing store is created with the schema: an
  // SQLite file (and its folders), an empty SQLite file, or the tables in a PostgreSQL database
  // (safe when many processes start at once). Throws InputError naming the database when it is
  // missing (without `create`), a folder, not an SQLite file, not a jointdq history, a history
  // written by a newer jointdq, corrupt, read-only, unreachable, or locked for longer than
  // `busy_timeout`. A refused database is never modified.
  static HistoryDb Open(const HistoryLocation& db, bool create,
                        std::chrono::milliseconds busy_timeout = kDefaultBusyTimeout);

  // Opens an existing history for reading only (an SQLite file may be read-only; a PostgreSQL
  // connection runs read-only transactions); same checks. Creates nothing.
  static HistoryDb OpenReadOnly(const HistoryLocation& db,
                                std::chrono::milliseconds busy_timeout = kDefaultBusyTimeout);

  HistoryDb(HistoryDb&&) noexcept;
  HistoryDb& operator=(HistoryDb&&) noexcept;
  ~HistoryDb();

  const HistoryLocation& location() const { return location_; }

  // Records one inspection in one transaction and returns its row id. An earlier row of the same
  // joint with the same report_dir (a re-run into the same folder) is replaced in that same
  // transaction. Throws InputError for an invalid field (nothing is written) or when the write
  // fails (the transaction is rolled back; earlier inspections are untouched).
  int64_t Record(const Inspection& inspection);

  // Copies every inspection of `source` into this history in one transaction (all or nothing).
  // A row of the same joint and report folder already here is replaced by the source's, unless
  // it was recorded at the same time or later (then it is kept): importing the same source again
  // adds nothing. Throws InputError as Record does; the first invalid row names its joint.
  ImportCounts Import(const HistoryDb& source);

  // All inspections of a joint, oldest first: by date, then recorded_at, then row id.
  [[nodiscard]] std::vector<Inspection> ForJoint(const std::string& joint_id) const;

  // The ids of all joints with at least one inspection, sorted (bytewise).
  [[nodiscard]] std::vector<std::string> Joints() const;

  // One summary per joint, sorted by joint id.
  [[nodiscard]] std::vector<JointSummary> JointSummaries() const;

  // Total number of inspections of all joints.
  [[nodiscard]] int64_t InspectionCount() const;

 private:
  HistoryDb(HistoryLocation location, std::unique_ptr<HistoryStore> store, bool read_only);

  HistoryLocation location_;
  std::unique_ptr<HistoryStore> store_;
  bool read_only_ = false;
};

}  // namespace jointdq::history

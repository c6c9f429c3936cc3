// The inspection history (an SQLite file) opened on a foreign or damaged file: jointdq history
// reads it, jointdq run records into it. The input is the whole database file.
#include <filesystem>

#include "core/error.h"
#include "fuzz/fuzz_input.h"
#include "history/history.h"

namespace {

void RemoveDatabase(const std::filesystem::path& db) {
  std::error_code ec;
  for (const char* suffix : {"", "-journal", "-wal", "-shm"}) {
    std::filesystem::remove(db.string() + suffix, ec);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace jointdq::fuzz;
  namespace history = jointdq::history;
  const auto db = ScratchDir() / "history.sqlite";
  RemoveDatabase(db);
  WriteScratch("history.sqlite", AsText(data, size));
  try {
    const history::HistoryDb reader = history::HistoryDb::OpenReadOnly(db);
    for (const std::string& joint : reader.Joints()) (void)reader.ForJoint(joint);
    (void)reader.JointSummaries();
    (void)reader.InspectionCount();
  } catch (const jointdq::InputError&) {
  }
  try {
    history::HistoryDb writer = history::HistoryDb::Open(db, /*create=*/false);
    history::Inspection insp;
    insp.joint_id = "J17";
    insp.date = "2026-06-01";
    insp.report_dir = (ScratchDir() / "report").string();
    insp.input = "sweep.mp4";
    insp.jdi_percent = 2.4;
    (void)writer.Record(insp);
    (void)writer.ForJoint("J17");
  } catch (const jointdq::InputError&) {
  }
  return 0;
}

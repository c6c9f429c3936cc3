// jointdq history JOINT_ID: the time series of a joint's inspections, its trend plot, CSV and
// JSON; jointdq history --list: the joints in the history database; jointdq history --import
// FROM: a copy of another history into it (docs/history.md). The database is an SQLite file or
// a PostgreSQL URI.
#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "history/history.h"
#include "history/trend_plot.h"

namespace jointdq::app {
namespace {

namespace fs = std::filesystem;

struct HistoryArgs {
  std::string joint_id;
  std::optional<std::string> db;           // a file or a URI; none: DefaultHistoryDbPath()
  std::optional<std::string> import_from;  // --import: a file or a URI
  fs::path plot;
  bool no_plot = false;
  fs::path csv;
  fs::path json;
  bool list = false;
  bool quiet = false;
  double accept_below_percent = 3.0;
};

// A file name made of the joint id: letters, digits, '.', '-' and '_' kept, the rest '_'.
std::string SanitizedFileStem(const std::string& joint_id) {
  std::string out;
  for (const char c : joint_id) {
    const auto u = static_cast<unsigned char>(c);
    const bool keep = std::isalnum(u) || c == '-' || c == '_' || c == '.';
    if (keep) {
      out += c;
    } else if (out.empty() || out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && (out.front() == '.' || out.front() == '_')) out.erase(out.begin());
  if (out.size() > 100) out.resize(100);
  return out.empty() ? "joint" : out;
}

// Refuses an output path whose folder is missing or that would overwrite the database.
void CheckOutputPath(const fs::path& out, const history::HistoryLocation& db, const char* option) {
  if (out.empty()) return;
  std::error_code ec;
  if (!db.is_postgres() && fs::equivalent(out, db.file(), ec)) {
    throw InputError(std::string(option) + " " + out.string() +
                     ": would overwrite the history database; choose another file name");
  }
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw FileError(out, "cannot write: folder '" + parent.string() + "' does not exist");
  }
  if (fs::is_directory(out, ec)) throw FileError(out, "cannot write: it is a folder");
}

int DaysBetween(const std::string& from, const std::string& to) {
  auto day = [](const std::string& d) {
    const std::chrono::year_month_day ymd{
        std::chrono::year(std::stoi(d.substr(0, 4))),
        std::chrono::month(static_cast<unsigned>(std::stoi(d.substr(5, 2)))),
        std::chrono::day(static_cast<unsigned>(std::stoi(d.substr(8, 2))))};
    return std::chrono::sys_days(ymd).time_since_epoch().count();
  };
  return static_cast<int>(day(to) - day(from));
}

std::string Verdict(bool acceptable) { return acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE"; }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string HistoryCsv(const std::vector<history::Inspection>& rows) {
  std::ostringstream out;
  out << "joint_id,site,date,recorded_at,jdi_percent,damage_area_mm2,acceptable,decided_by,"
         "threshold,spalls,max_depth_mm,report_dir,input\n";
  for (const history::Inspection& r : rows) {
    out << CsvField(r.joint_id) << ',' << CsvField(r.site) << ',' << r.date << ',' << r.recorded_at
        << ',' << fmt::format("{:.4f}", r.jdi_percent) << ','
        << fmt::format("{:.3f}", r.damage_area_mm2) << ',' << (r.acceptable ? "true" : "false")
        << ',' << r.decided_by << ',' << r.threshold << ',' << r.spalls << ','
        << fmt::format("{:.3f}", r.max_depth_mm) << ',' << CsvField(r.report_dir) << ','
        << CsvField(r.input) << '\n';
  }
  return out.str();
}

nlohmann::json HistoryJson(const std::string& joint_id, const history::HistoryLocation& db,
                           const std::vector<history::Inspection>& rows) {
  nlohmann::json j;
  j["schema"] = "jointdq.history/1";
  j["joint_id"] = joint_id;
  j["database"] =
      db.is_postgres() ? db.string() : fs::absolute(db.file()).lexically_normal().string();
  j["inspections"] = nlohmann::json::array();
  for (const history::Inspection& r : rows) {
    j["inspections"].push_back({{"date", r.date},
                                {"recorded_at", r.recorded_at},
                                {"site", r.site},
                                {"jdi_percent", r.jdi_percent},
                                {"damage_area_mm2", r.damage_area_mm2},
                                {"acceptable", r.acceptable},
                                {"decided_by", r.decided_by},
                                {"threshold", r.threshold},
                                {"spalls", r.spalls},
                                {"max_depth_mm", r.max_depth_mm},
                                {"report_dir", r.report_dir},
                                {"input", r.input}});
  }
  return j;
}

std::string Signed(double v, int decimals) {
  return fmt::format("{}{:.{}f}", v >= 0 ? "+" : "-", std::fabs(v), decimals);
}

void PrintTable(const HistoryArgs& args, const std::string& db,
                const std::vector<history::Inspection>& rows) {
  const history::Inspection& last = rows.back();
  fmt::print("jointdq history: joint {}{}, {} inspection{} in {}\n", last.joint_id,
             last.site.empty() ? "" : " (site " + last.site + ")", rows.size(),
             rows.size() == 1 ? "" : "s", db);
  fmt::print("  {:<10}  {:>6}  {:>6}  {:>10}  {:>9}  {:<14}  {:>6}  {:>9}  {}\n", "date", "JDI %",
             "change", "damage mm2", "change", "verdict", "spalls", "depth mm", "report");
  for (size_t i = 0; i < rows.size(); ++i) {
    const history::Inspection& r = rows[i];
    const std::string d_jdi = i == 0 ? "-" : Signed(r.jdi_percent - rows[i - 1].jdi_percent, 2);
    const std::string d_area =
        i == 0 ? "-" : Signed(r.damage_area_mm2 - rows[i - 1].damage_area_mm2, 1);
    fmt::print("  {:<10}  {:>6.2f}  {:>6}  {:>10.1f}  {:>9}  {:<14}  {:>6}  {:>9.1f}  {}\n", r.date,
               r.jdi_percent, d_jdi, r.damage_area_mm2, d_area, Verdict(r.acceptable), r.spalls,
               r.max_depth_mm, r.report_dir);
  }
  if (rows.size() >= 2) {
    const history::Inspection& prev = rows[rows.size() - 2];
    const int days = DaysBetween(prev.date, last.date);
    fmt::print("  since {} ({} day{}): JDI {} points, damage {} mm2", prev.date, days,
               days == 1 ? "" : "s", Signed(last.jdi_percent - prev.jdi_percent, 2),
               Signed(last.damage_area_mm2 - prev.damage_area_mm2, 1));
    if (prev.acceptable != last.acceptable) {
      fmt::print(", verdict now {}", Verdict(last.acceptable));
    }
    fmt::print("\n");
  }
  if (!args.plot.empty()) fmt::print("  trend plot   {}\n", args.plot.string());
  if (!args.csv.empty()) fmt::print("  csv          {}\n", args.csv.string());
  if (!args.json.empty()) fmt::print("  json         {}\n", args.json.string());
}

void PrintJointList(const std::string& db, const std::vector<history::JointSummary>& joints) {
  fmt::print("jointdq history: {} joint{} in {}\n", joints.size(), joints.size() == 1 ? "" : "s",
             db);
  if (joints.empty()) return;
  fmt::print("  {:<24}  {:>11}  {:<10}  {:<10}  {:>10}  {:<14}  {}\n", "joint", "inspections",
             "first", "latest", "latest JDI", "verdict", "site");
  for (const history::JointSummary& j : joints) {
    fmt::print("  {:<24}  {:>11}  {:<10}  {:<10}  {:>10.2f}  {:<14}  {}\n", j.joint_id,
               j.inspections, j.first_date, j.last_date, j.latest_jdi_percent,
               Verdict(j.latest_acceptable), j.site);
  }
}

[[noreturn]] void ThrowUnknownJoint(const std::string& joint_id, const std::string& db,
                                    const std::vector<std::string>& known) {
  std::string message = "joint '" + joint_id + "' has no inspections in " + db;
  if (known.empty()) {
    message += " (it holds no inspections yet)";
  } else if (known.size() <= 10) {
    message += "; known joints: ";
    for (size_t i = 0; i < known.size(); ++i) message += (i ? ", " : "") + known[i];
  } else {
    message +=
        "; it holds " + std::to_string(known.size()) + " joints, see 'jointdq history --list'";
  }
  throw InputError(message);
}

// True when both name the same SQLite file or the same PostgreSQL URI.
bool SameDatabase(const history::HistoryLocation& a, const history::HistoryLocation& b) {
  if (a.is_postgres() || b.is_postgres()) return a == b;
  std::error_code ec;
  return fs::equivalent(a.file(), b.file(), ec) ||
         fs::absolute(a.file(), ec).lexically_normal() ==
             fs::absolute(b.file(), ec).lexically_normal();
}

// jointdq history --import FROM: every inspection of FROM into the --db history, in one
// transaction of it (created when missing).
void RunImport(const HistoryArgs& args, const history::HistoryLocation& target) {
  if (!args.joint_id.empty() || args.list || !args.plot.empty() || args.no_plot ||
      !args.csv.empty() || !args.json.empty()) {
    throw InputError(
        "--import copies a whole history; it takes no JOINT_ID, --list, --plot, --csv or --json");
  }
  if (args.import_from->empty()) throw InputError("--import: the source database is empty");
  const history::HistoryLocation source(*args.import_from);
  if (SameDatabase(source, target)) {
    throw InputError("--import " + source.string() + ": is the --db history itself");
  }
  const history::HistoryDb from = history::HistoryDb::OpenReadOnly(source);
  history::HistoryDb to = history::HistoryDb::Open(target, /*create=*/true);
  const history::ImportCounts c = to.Import(from);
  if (args.quiet) return;
  fmt::print("jointdq history: imported {} inspection{} of {} joint{} from {} into {}\n",
             c.inspections, c.inspections == 1 ? "" : "s", c.joints, c.joints == 1 ? "" : "s",
             source.string(), target.string());
  fmt::print("  {} new, {} replaced an earlier copy, {} kept (the same or a later recording)\n",
             c.added, c.replaced, c.kept);
}

history::HistoryLocation DbLocation(const HistoryArgs& args) {
  if (args.db && args.db->empty()) throw InputError("--db: the database path is empty");
  return args.db ? history::HistoryLocation(*args.db)
                 : history::HistoryLocation(history::DefaultHistoryDbPath());
}

void RunHistory(HistoryArgs& args) {
  if (args.import_from) {
    RunImport(args, DbLocation(args));
    return;
  }
  if (args.list == !args.joint_id.empty()) {
    throw InputError("give either a JOINT_ID or --list (or --import FROM)");
  }
  if (!std::isfinite(args.accept_below_percent) || args.accept_below_percent <= 0) {
    throw InputError("--accept-below " + fmt::format("{:g}", args.accept_below_percent) +
                     ": must be a positive JDI %");
  }
  const history::HistoryLocation db_location = DbLocation(args);
  const std::string db_name = db_location.string();
  const history::HistoryDb db = history::HistoryDb::OpenReadOnly(db_location);
  if (args.list) {
    if (!args.plot.empty() || !args.csv.empty() || !args.json.empty()) {
      throw InputError("--list prints the joints only; --plot, --csv and --json need a JOINT_ID");
    }
    if (!args.quiet) PrintJointList(db_name, db.JointSummaries());
    return;
  }
  history::ValidateJointId(args.joint_id);
  const std::vector<history::Inspection> rows = db.ForJoint(args.joint_id);
  if (rows.empty()) ThrowUnknownJoint(args.joint_id, db_name, db.Joints());

  if (args.no_plot) {
    args.plot.clear();
  } else if (args.plot.empty()) {
    args.plot = fs::path(SanitizedFileStem(args.joint_id) + "-trend.png");
  }
  CheckOutputPath(args.plot, db_location, "--plot");
  CheckOutputPath(args.csv, db_location, "--csv");
  CheckOutputPath(args.json, db_location, "--json");
  if (!args.plot.empty()) {
    std::string ext = args.plot.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".png") throw FileError(args.plot, "the trend plot must be a .png file");
  }

  // Everything is rendered before anything is written; each file is written atomically.
  const std::vector<unsigned char> png =
      args.plot.empty() ? std::vector<unsigned char>{}
                        : history::RenderTrendPlotPng(rows, args.accept_below_percent);
  const std::string csv = args.csv.empty() ? "" : HistoryCsv(rows);
  const std::string json =
      args.json.empty() ? "" : HistoryJson(args.joint_id, db_location, rows).dump(2) + "\n";
  if (!args.plot.empty()) {
    WriteFileAtomically(args.plot, [&](std::ostream& out) {
      out.write(reinterpret_cast<const char*>(png.data()),
                static_cast<std::streamsize>(png.size()));
    });
  }
  if (!args.csv.empty()) WriteTextFileAtomically(args.csv, csv);
  if (!args.json.empty()) WriteTextFileAtomically(args.json, json);
  if (!args.quiet) PrintTable(args, db_name, rows);
}

}  // namespace

void AddHistoryCommand(CLI::App& app) {
  auto args = std::make_shared<HistoryArgs>();
  CLI::App* cmd = app.add_subcommand(
      "history",
      "Print the inspections of a joint over time (JDI, damaged area, verdict, change since the\n"
      "previous inspection) and write its trend plot. Inspections are recorded by\n"
      "'jointdq run --joint-id ID'. The history is an SQLite file or a PostgreSQL database;\n"
      "--import copies one into another.");
  cmd->add_option("JOINT_ID", args->joint_id, "The joint, as given to 'jointdq run --joint-id'");
  cmd->add_flag("--list", args->list, "List the joints in the history instead");
  cmd->add_option("--db", args->db,
                  "History database: an SQLite file (default: "
                  "$XDG_DATA_HOME/jointdq/history.sqlite, else "
                  "~/.local/share/jointdq/history.sqlite) or a PostgreSQL URI "
                  "postgresql://[USER@]HOST[:PORT]/DBNAME (keep the password in ~/.pgpass, "
                  "PGPASSWORD or PGSERVICE, not in the URI)");
  cmd->add_option("--import", args->import_from,
                  "Copy every inspection of the history FROM (an SQLite file or a PostgreSQL "
                  "URI) into --db, in one transaction; importing again adds nothing")
      ->type_name("FROM");
  CLI::Option* plot = cmd->add_option("--plot", args->plot,
                                      "Trend plot of JDI and damaged area over time (PNG; default "
                                      "./JOINT_ID-trend.png)");
  cmd->add_flag("--no-plot", args->no_plot, "Do not write the trend plot")->excludes(plot);
  cmd->add_option("--csv", args->csv, "Also write the time series as CSV");
  cmd->add_option("--json", args->json, "Also write the time series as JSON");
  cmd->add_option("--accept-below", args->accept_below_percent,
                  "Acceptance line of the trend plot, JDI %")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on success");
  cmd->callback([args] { RunHistory(*args); });
}

}  // namespace jointdq::app

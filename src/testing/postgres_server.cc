#include "testing/postgres_server.h"

#include <pwd.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace jointdq::testing {
namespace {

namespace fs = std::filesystem;

// The port only names the socket file (.s.PGSQL.5432) inside the server's own folder, so it
// cannot collide with another server.
constexpr int kPort = 5432;

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string Tail(const std::string& text, size_t n = 2000) {
  return text.size() > n ? "..." + text.substr(text.size() - n) : text;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

fs::path TemporaryPostgres::BinDir() {
  const char* dir = std::getenv("JOINTDQ_PG_BINDIR");
  return dir && *dir ? fs::path(dir) : fs::path("/usr/lib/postgresql/15/bin");
}

std::string TemporaryPostgres::Unavailable() {
  std::error_code ec;
  for (const char* program : {"initdb", "pg_ctl", "psql"}) {
    if (!fs::exists(BinDir() / program, ec)) {
      return "no PostgreSQL server programs: " + (BinDir() / program).string() +
             " is missing (install them with 'apt-get install postgresql-15', or set "
             "JOINTDQ_PG_BINDIR to the folder of initdb)";
    }
  }
  if (geteuid() == 0 && !getpwnam("postgres")) {
    return "running as root, the test server needs the OS user 'postgres' (apt-get install "
           "postgresql-15 creates it)";
  }
  if (geteuid() == 0 && !fs::exists("/usr/sbin/runuser", ec) && !fs::exists("/sbin/runuser", ec)) {
    return "running as root, the test server needs runuser (util-linux) to run as 'postgres'";
  }
  return "";
}

TemporaryPostgres::TemporaryPostgres() {
  if (const std::string why = Unavailable(); !why.empty()) throw std::runtime_error(why);
  std::string pattern = (fs::temp_directory_path() / "jointdq_pg_XXXXXX").string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw std::runtime_error("cannot create a temporary folder");
  dir_ = buf.data();
  as_postgres_user_ = geteuid() == 0;
  try {
    if (as_postgres_user_) {
      const passwd* pw = getpwnam("postgres");
      if (chown(dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) {
        throw std::runtime_error("cannot give " + dir_.string() + " to the postgres user");
      }
    }
    const CommandResult init = RunCommand(AsServerUser(
        Quote((BinDir() / "initdb").string()) + " -D " + Quote((dir_ / "data").string()) +
        " -U postgres --auth=trust --encoding=UTF8 --no-locale --no-sync --no-instructions"));
    if (init.exit_code != 0) throw std::runtime_error("initdb failed: " + Tail(init.output));
    std::ofstream(dir_ / "data" / "postgresql.conf", std::ios::app)
        << "\nlisten_addresses = ''\nunix_socket_directories = '" << dir_.string()
        << "'\nport = " << kPort << "\n";
    const CommandResult start = RunCommand(AsServerUser(
        Quote((BinDir() / "pg_ctl").string()) + " -D " + Quote((dir_ / "data").string()) + " -l " +
        Quote((dir_ / "server.log").string()) + " -w -t 60 start"));
    started_ = true;  // stop it even when pg_ctl gave up waiting
    if (start.exit_code != 0) {
      throw std::runtime_error("the PostgreSQL server did not start: " + Tail(start.output) +
                               Tail(ReadFile(dir_ / "server.log")));
    }
  } catch (...) {
    Stop();
    throw;
  }
}

TemporaryPostgres::~TemporaryPostgres() { Stop(); }

void TemporaryPostgres::Stop() {
  if (started_) {
    (void)RunCommand(AsServerUser(Quote((BinDir() / "pg_ctl").string()) + " -D " +
                                  Quote((dir_ / "data").string()) + " -m fast -w stop"));
    started_ = false;
  }
  std::error_code ec;
  if (!dir_.empty()) fs::remove_all(dir_, ec);
}

std::string TemporaryPostgres::AsServerUser(const std::string& command) const {
  return as_postgres_user_ ? "runuser -u postgres -- " + command : command;
}

std::string TemporaryPostgres::Uri(const std::string& db) const {
  return "postgresql:///" + db + "?host=" + dir_.string() + "&port=" + std::to_string(kPort) +
         "&user=postgres";
}

void TemporaryPostgres::CreateDatabase(const std::string& db) const {
  Psql("postgres", "CREATE DATABASE \"" + db + "\"");
}

std::string TemporaryPostgres::Psql(const std::string& db, const std::string& sql) const {
  const fs::path script = dir_ / ("psql-" + std::to_string(getpid()) + ".sql");
  std::ofstream(script) << sql << "\n";
  const CommandResult r = RunClient("psql", "-X -q -A -t -v ON_ERROR_STOP=1 -d " + Quote(Uri(db)) +
                                                " -f " + Quote(script.string()));
  std::error_code ec;
  fs::remove(script, ec);
  if (r.exit_code != 0) throw std::runtime_error("psql failed: " + Tail(r.output));
  return r.output;
}

CommandResult TemporaryPostgres::RunClient(const std::string& program,
                                           const std::string& args) const {
  return RunCommand(Quote((BinDir() / program).string()) + " " + args);
}

}  // namespace jointdq::testing

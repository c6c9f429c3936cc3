// A throwaway PostgreSQL server for tests and benchmarks of the history's PostgreSQL store: a
// new cluster in a temporary folder that listens only on a unix socket in that folder (no TCP),
// stopped and removed when the object is destroyed. Run as root, the server runs as the
// `postgres` OS user, since PostgreSQL refuses to run as root.
#pragma once

#include <filesystem>
#include <string>

#include "testing/run_command.h"

namespace jointdq::testing {

class TemporaryPostgres {
 public:
  // The folder of initdb, pg_ctl, psql and pg_amcheck: $JOINTDQ_PG_BINDIR, else Debian 12's
  // /usr/lib/postgresql/15/bin.
  static std::filesystem::path BinDir();

  // Empty when a server can be started here; else why not and what to install.
  static std::string Unavailable();

  // Creates and starts the cluster. Throws std::runtime_error with the output of initdb or the
  // server log when it fails (and removes what it made).
  TemporaryPostgres();
  TemporaryPostgres(const TemporaryPostgres&) = delete;
  TemporaryPostgres& operator=(const TemporaryPostgres&) = delete;
  // Stops the server and removes the folder.
  ~TemporaryPostgres();

  // A libpq URI of database `db` on this server, as its superuser `postgres`.
  [[nodiscard]] std::string Uri(const std::string& db) const;

  // The folder of the socket (and of the cluster, in data/).
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

  void CreateDatabase(const std::string& db) const;

  // Runs SQL with psql on `db` and returns its unaligned, tuples-only output; throws
  // std::runtime_error when psql fails.
  std::string Psql(const std::string& db, const std::string& sql) const;

  // Runs a client program of BinDir() (e.g. "pg_amcheck") with `args`, stdout and stderr
  // together.
  [[nodiscard]] CommandResult RunClient(const std::string& program, const std::string& args) const;

 private:
  void Stop();
  // `command` run as the server's OS user.
  [[nodiscard]] std::string AsServerUser(const std::string& command) const;

  std::filesystem::path dir_;
  bool as_postgres_user_ = false;
  bool started_ = false;
};

}  // namespace jointdq::testing

// Where a joint history is kept: an SQLite file, or a PostgreSQL database named by a libpq
// connection URI (postgresql://... or postgres://...). The one rule that tells them apart is
// IsPostgresUri; --db on `jointdq run` and `jointdq history` follows it.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace jointdq::history {

// True when `db` starts with "postgresql://" or "postgres://" (libpq's URI prefixes, case
// sensitive as libpq's are). Anything else is an SQLite file path.
[[nodiscard]] bool IsPostgresUri(std::string_view db);

// True when the URI carries a password: in its user info (user:PASSWORD@host) or as a
// password=... query parameter.
[[nodiscard]] bool UriHasPassword(std::string_view uri);

// The URI with every password (user info and password=... parameters) replaced by "***";
// everything else unchanged. Only this form is ever printed.
[[nodiscard]] std::string MaskUriPassword(std::string_view uri);

// `text` (a message about the URI) with every password of `uri` in it replaced by "***".
[[nodiscard]] std::string ScrubUriPasswords(std::string text, std::string_view uri);

class HistoryLocation {
 public:
  HistoryLocation() = default;
  // A PostgreSQL URI when IsPostgresUri(db), else an SQLite file path. Implicit, so that a path
  // or a --db string can be passed wherever a location is wanted.
  HistoryLocation(std::string db);  // NOLINT(google-explicit-constructor)
  HistoryLocation(const char* db) : HistoryLocation(std::string(db)) {}  // NOLINT
  HistoryLocation(const std::filesystem::path& db)                       // NOLINT
      : HistoryLocation(db.string()) {}

  [[nodiscard]] bool is_postgres() const { return postgres_; }
  [[nodiscard]] bool empty() const { return db_.empty(); }

  // The SQLite file (meaningful only when !is_postgres()).
  [[nodiscard]] std::filesystem::path file() const { return db_; }

  // The connection URI exactly as given, password included: for libpq only, never printed.
  [[nodiscard]] const std::string& uri() const { return db_; }

  // For messages: the file path, or the URI with its password masked.
  [[nodiscard]] std::string string() const;

  friend bool operator==(const HistoryLocation&, const HistoryLocation&) = default;

 private:
  std::string db_;
  bool postgres_ = false;
};

}  // namespace jointdq::history

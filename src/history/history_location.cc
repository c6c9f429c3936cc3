#include "history/history_location.h"

#include <utility>
#include <vector>

namespace jointdq::history {
namespace {

constexpr std::string_view kPostgresqlPrefix = "postgresql://";
constexpr std::string_view kPostgresPrefix = "postgres://";

// The parts of a URI that can hold a password, as libpq splits it: the user info is everything
// between "://" and an '@' that comes before the first '/'; the query is what follows the first
// '?' after it.
struct UriParts {
  size_t userinfo_begin = 0, userinfo_end = 0;  // [begin, end); empty when there is no '@'
  size_t query_begin = std::string_view::npos;  // just after the '?'
};

UriParts SplitUri(std::string_view uri) {
  UriParts parts;
  const size_t start = uri.substr(0, kPostgresqlPrefix.size()) == kPostgresqlPrefix
                           ? kPostgresqlPrefix.size()
                           : kPostgresPrefix.size();
  size_t p = start;
  while (p < uri.size() && uri[p] != '@' && uri[p] != '/') ++p;
  size_t rest = start;
  if (p < uri.size() && uri[p] == '@') {
    parts.userinfo_begin = start;
    parts.userinfo_end = p;
    rest = p + 1;
  }
  const size_t q = uri.find('?', rest);
  if (q != std::string_view::npos) parts.query_begin = q + 1;
  return parts;
}

// Calls f(value_begin, value_end) for the value of every password=... query parameter.
template <typename F>
void ForEachPasswordParameter(std::string_view uri, const UriParts& parts, F&& f) {
  if (parts.query_begin == std::string_view::npos) return;
  size_t p = parts.query_begin;
  while (p <= uri.size()) {
    size_t end = uri.find('&', p);
    if (end == std::string_view::npos) end = uri.size();
    const std::string_view param = uri.substr(p, end - p);
    constexpr std::string_view kKey = "password=";
    if (param.substr(0, kKey.size()) == kKey) f(p + kKey.size(), end);
    p = end + 1;
  }
}

// The [begin, end) ranges of every non-empty password in the URI, in order.
std::vector<std::pair<size_t, size_t>> PasswordRanges(std::string_view uri) {
  std::vector<std::pair<size_t, size_t>> secrets;
  if (!IsPostgresUri(uri)) return secrets;
  const UriParts parts = SplitUri(uri);
  const std::string_view userinfo =
      uri.substr(parts.userinfo_begin, parts.userinfo_end - parts.userinfo_begin);
  const size_t colon = userinfo.find(':');
  if (colon != std::string_view::npos && colon + 1 < userinfo.size()) {
    secrets.emplace_back(parts.userinfo_begin + colon + 1, parts.userinfo_end);
  }
  ForEachPasswordParameter(uri, parts, [&](size_t begin, size_t end) {
    if (end > begin) secrets.emplace_back(begin, end);
  });
  return secrets;
}

}  // namespace

bool IsPostgresUri(std::string_view db) {
  return db.substr(0, kPostgresqlPrefix.size()) == kPostgresqlPrefix ||
         db.substr(0, kPostgresPrefix.size()) == kPostgresPrefix;
}

bool UriHasPassword(std::string_view uri) { return !PasswordRanges(uri).empty(); }

std::string MaskUriPassword(std::string_view uri) {
  const std::vector<std::pair<size_t, size_t>> secrets = PasswordRanges(uri);
  std::string out;
  size_t p = 0;
  for (const auto& [begin, end] : secrets) {
    out.append(uri.substr(p, begin - p));
    out += "***";
    p = end;
  }
  out.append(uri.substr(p));
  return out;
}

HistoryLocation::HistoryLocation(std::string db)
    : db_(std::move(db)), postgres_(IsPostgresUri(db_)) {}

std::string ScrubUriPasswords(std::string text, std::string_view uri) {
  for (const auto& [begin, end] : PasswordRanges(uri)) {
    const std::string secret(uri.substr(begin, end - begin));
    for (size_t p; (p = text.find(secret)) != std::string::npos;)
      text.replace(p, secret.size(), "***");
  }
  return text;
}

std::string HistoryLocation::string() const { return postgres_ ? MaskUriPassword(db_) : db_; }

}  // namespace jointdq::history

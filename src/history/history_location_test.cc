#include "history/history_location.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace jointdq::history {
namespace {

TEST(HistoryLocationTest, OnlyLibpqUriPrefixesArePostgres) {
  for (const char* uri : {"postgresql://db.example/jointdq", "postgres://db.example/jointdq",
                          "postgresql:///jointdq?host=/run/postgresql", "postgresql://"}) {
    EXPECT_TRUE(IsPostgresUri(uri)) << uri;
  }
  for (const char* file : {"", "history.sqlite", "/data/history.sqlite", "postgresql:/x",
                           "Postgresql://db/x", "POSTGRES://db/x", "./postgresql://x", "postgresql",
                           "host=db dbname=jointdq", "sqlite://x"}) {
    EXPECT_FALSE(IsPostgresUri(file)) << file;
  }
}

TEST(HistoryLocationTest, MasksEveryPasswordAndNothingElse) {
  struct Case {
    const char* uri;
    const char* masked;
    bool has_password;
  };
  for (const Case& c : {
           Case{"postgresql://jdq:s3cret@db.example/jointdq",
                "postgresql://jdq:***@db.example/jointdq", true},
           Case{"postgres://jdq:s3cret@db.example:5433/jointdq?sslmode=require",
                "postgres://jdq:***@db.example:5433/jointdq?sslmode=require", true},
           Case{"postgresql://db.example/jointdq?user=jdq&password=s3cret&sslmode=require",
                "postgresql://db.example/jointdq?user=jdq&password=***&sslmode=require", true},
           Case{"postgresql://jdq:a@db/x?password=b", "postgresql://jdq:***@db/x?password=***",
                true},
           // libpq takes everything before the '@' as user info, '?' and ':' included.
           Case{"postgresql://jdq:pa?ss:w@db/x", "postgresql://jdq:***@db/x", true},
           Case{"postgresql://jdq@db.example/jointdq", "postgresql://jdq@db.example/jointdq",
                false},
           Case{"postgresql://jdq:@db/x", "postgresql://jdq:@db/x", false},
           Case{"postgresql://db/x?password=", "postgresql://db/x?password=", false},
           // An '@' after the first '/' is part of the database name, not user info.
           Case{"postgresql://db/x:y@z", "postgresql://db/x:y@z", false},
           Case{"postgresql://db/x?passwordless=1", "postgresql://db/x?passwordless=1", false},
           Case{"/data/jdq:secret@host/history.sqlite", "/data/jdq:secret@host/history.sqlite",
                false},
       }) {
    EXPECT_EQ(MaskUriPassword(c.uri), c.masked) << c.uri;
    EXPECT_EQ(UriHasPassword(c.uri), c.has_password) << c.uri;
  }
}

TEST(HistoryLocationTest, ScrubsPasswordsOutOfMessages) {
  EXPECT_EQ(ScrubUriPasswords("invalid percent-encoded token: \"pa%zzss\"",
                              "postgresql://jdq:pa%zzss@db/x"),
            "invalid percent-encoded token: \"***\"");
  EXPECT_EQ(ScrubUriPasswords("no secret here", "postgresql://jdq@db/x"), "no secret here");
}

TEST(HistoryLocationTest, PrintsTheFileOrTheMaskedUri) {
  const HistoryLocation file(std::filesystem::path("/data/history.sqlite"));
  EXPECT_FALSE(file.is_postgres());
  EXPECT_EQ(file.file(), std::filesystem::path("/data/history.sqlite"));
  EXPECT_EQ(file.string(), "/data/history.sqlite");

  const HistoryLocation uri("postgresql://jdq:s3cret@db.example/jointdq");
  EXPECT_TRUE(uri.is_postgres());
  EXPECT_EQ(uri.uri(), "postgresql://jdq:s3cret@db.example/jointdq");
  EXPECT_EQ(uri.string(), "postgresql://jdq:***@db.example/jointdq");
  // The same rule for every way of passing it.
  EXPECT_TRUE(HistoryLocation(std::filesystem::path("postgres://db/x")).is_postgres());
  EXPECT_TRUE(HistoryLocation(std::string("postgres://db/x")).is_postgres());
  EXPECT_EQ(HistoryLocation("a.sqlite"), HistoryLocation(std::filesystem::path("a.sqlite")));
  EXPECT_TRUE(HistoryLocation().empty());
}

}  // namespace
}  // namespace jointdq::history

#include "core/error.h"

#include <gtest/gtest.h>

namespace jointdq {
namespace {

TEST(Error, FileErrorIsOneLineNamingTheFile) {
  const InputError e = FileError("/data/joint.ply", "truncated after 3 of 10 faces");
  EXPECT_STREQ(e.what(), "/data/joint.ply: truncated after 3 of 10 faces");
}

}  // namespace
}  // namespace jointdq

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "pipeline/inspect.h"

namespace fs = std::filesystem;

namespace jointdq::pipeline {
namespace {

fs::path WriteCsv(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_manifest_test";
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

TEST(Manifest, ReadsRowsWithOverridesAndRelativePaths) {
  const fs::path csv = WriteCsv("a.csv",
                                "input,report_dir,joint_id,site,date,marker_mm,threshold\n"
                                "# a comment\n"
                                "j1.mp4,out/j1,J-1,\"Main St, north\",2026-05-01,40,\n"
                                "/data/j2,/tmp/r2,J-2,,,,210\r\n"
                                "\n");
  InspectOptions defaults;
  defaults.assume_length_mm = 500;
  const auto rows = ReadManifest(csv, defaults);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].line, 3);
  EXPECT_EQ(rows[0].options.input, csv.parent_path() / "j1.mp4");
  EXPECT_EQ(rows[0].options.report_dir, csv.parent_path() / "out/j1");
  EXPECT_EQ(rows[0].options.site, "Main St, north");
  EXPECT_EQ(rows[0].options.marker_mm, 40);
  EXPECT_EQ(rows[0].options.assume_length_mm, 0);  // the row's marker size replaces it
  EXPECT_EQ(rows[0].options.threshold, 230);
  EXPECT_EQ(rows[1].options.input, "/data/j2");
  EXPECT_EQ(rows[1].options.threshold, 210);
  EXPECT_EQ(rows[1].options.assume_length_mm, 500);
}

TEST(Manifest, ProblemsNameFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      (void)ReadManifest(WriteCsv("bad.csv", text), {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("input,colour\nx,y\n").find("line 1: unknown column 'colour'"),
            std::string::npos);
  EXPECT_NE(message("input,joint_id\nx,y\n").find("needs the columns input and report_dir"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir\nx\n").find("line 2: 1 fields, the header has 2"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir,marker_mm\nx,y,big\n").find("'big' is not a number"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir\na,r\nb,r\n").find("line 3: report_dir"), std::string::npos);
  EXPECT_NE(message("input,report_dir\n").find("lists no joints"), std::string::npos);
  EXPECT_NE(message("input,report_dir\n\"a,r\n").find("unterminated quote"), std::string::npos);
  EXPECT_THROW((void)ReadManifest("/no/such/manifest.csv", {}), InputError);
  // Found by fuzz/manifest_fuzz: 1e300 was cast to int (undefined behaviour), nan and inf passed.
  EXPECT_NE(message("input,report_dir,threshold\na,r,1e300\n")
                .find("line 2: column threshold: "
                      "'1e300' is not a whole number "
                      "from 0 to 255"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir,threshold\na,r,229.5\n").find("not a whole number"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir,marker_mm\na,r,nan\n").find("'nan' is not a number"),
            std::string::npos);
  EXPECT_NE(message("input,report_dir,assume_length_mm\na,r,-inf\n").find("is not a number"),
            std::string::npos);
}

}  // namespace
}  // namespace jointdq::pipeline

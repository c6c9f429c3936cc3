#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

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
  // The whole file's problems throw; a line's problem is kept with that line.
  auto message = [](const std::string& text) {
    try {
      for (const ManifestRow& row : ReadManifest(WriteCsv("bad.csv", text), {})) {
        if (!row.error.empty()) return row.error;
      }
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
  EXPECT_THROW((void)ReadManifest(WriteCsv("h.csv", "input,colour\nx,y\n"), {}), InputError);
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

TEST(Manifest, MarkerSizesPerJoint) {
  const auto rows = ReadManifest(WriteCsv("sizes.csv",
                                          "input,report_dir,marker_sizes\n"
                                          "a.mp4,ra,0:38.5 1:41\n"
                                          "b.mp4,rb,0:40;1:40\n"
                                          "c.mp4,rc,\n"),
                                 {});
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_TRUE(rows[0].error.empty()) << rows[0].error;
  EXPECT_EQ(rows[0].options.marker_mm_by_id, (std::map<int, double>{{0, 38.5}, {1, 41}}));
  EXPECT_NE(rows[1].error.find("line 3: column marker_sizes: 0:40;1:40: expected ID:MM"),
            std::string::npos)
      << rows[1].error;
  EXPECT_TRUE(rows[2].options.marker_mm_by_id.empty());
}

// A wrong line fails alone, named by its line number; the lines around it still run.
TEST(Manifest, AWrongLineIsKeptWithItsErrorAndTheOthersStay) {
  const auto rows = ReadManifest(WriteCsv("mixed.csv",
                                          "input,report_dir,threshold\n"
                                          "a.mp4,ra,200\n"
                                          "b.mp4,rb,300\n"
                                          "c.mp4\n"
                                          "d.mp4,ra,\n"
                                          "e.mp4,re,\n"),
                                 {});
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_TRUE(rows[0].error.empty()) << rows[0].error;
  EXPECT_EQ(rows[0].options.threshold, 200);
  EXPECT_NE(rows[1].error.find("line 3: column threshold"), std::string::npos) << rows[1].error;
  EXPECT_NE(rows[2].error.find("line 4: 1 fields"), std::string::npos) << rows[2].error;
  EXPECT_NE(rows[3].error.find("line 5: report_dir"), std::string::npos) << rows[3].error;
  EXPECT_TRUE(rows[4].error.empty()) << rows[4].error;
  EXPECT_EQ(rows[4].line, 6);
  EXPECT_EQ(rows[4].options.input.filename(), "e.mp4");
}

}  // namespace
}  // namespace jointdq::pipeline

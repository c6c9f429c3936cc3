#include "io/annotations.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace jointdq {
namespace {

std::filesystem::path FreshDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("jointdq_annotations_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void Touch(const std::filesystem::path& p) { std::ofstream(p) << "x"; }
void WriteText(const std::filesystem::path& p, const std::string& t) { std::ofstream(p) << t; }

// pycocotools' rleToString, to test the decoder against.
std::string EncodeCocoRle(const std::vector<std::uint32_t>& cnts) {
  std::string s;
  for (size_t i = 0; i < cnts.size(); ++i) {
    long long x = cnts[i];
    if (i > 2) x -= cnts[i - 2];
    bool more = true;
    while (more) {
      long long c = x & 0x1f;
      x >>= 5;
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

TEST(Annotations, CocoRleStringRoundTrip) {
  const std::vector<std::uint32_t> counts = {0, 5, 3, 100, 2, 70000, 1, 1, 40, 0, 7};
  EXPECT_EQ(DecodeCocoRleString(EncodeCocoRle(counts)), counts);
  EXPECT_THROW((void)DecodeCocoRleString("\x01"), InputError);
}

TEST(Annotations, ViaProjectAndExportFormats) {
  auto dir = FreshDir("via");
  Touch(dir / "a.jpg");
  Touch(dir / "b.jpg");
  const std::string regions =
      R"({"filename":"a.jpg","size":1,"regions":[
          {"shape_attributes":{"name":"polygon","all_points_x":[1,10,10],"all_points_y":[1,1,10]},"region_attributes":{}},
          {"shape_attributes":{"name":"rect","x":20,"y":30,"width":5,"height":4},"region_attributes":{}},
          {"shape_attributes":{"name":"circle","cx":50,"cy":50,"r":3},"region_attributes":{}}],
        "file_attributes":{}})";
  const std::string empty = R"({"filename":"b.jpg","size":1,"regions":[],"file_attributes":{}})";
  WriteText(dir / "export.json", "{\"a.jpg1\":" + regions + ",\"b.jpg1\":" + empty + "}");
  WriteText(dir / "project.json",
            "{\"_via_settings\":{},\"_via_img_metadata\":{\"a.jpg1\":" + regions + "}}");
  const auto exported = ReadViaAnnotations(dir / "export.json");
  ASSERT_EQ(exported.size(), 2u);
  EXPECT_EQ(exported[0].polygons.size(), 3u);
  EXPECT_EQ(exported[0].polygons[1][2], Eigen::Vector2d(25, 34));
  EXPECT_EQ(exported[0].polygons[2].size(), 32u);
  EXPECT_TRUE(exported[1].polygons.empty());
  const auto project = ReadAnnotatedImages(dir / "project.json");
  ASSERT_EQ(project.size(), 1u);
  EXPECT_EQ(project[0].image, dir / "a.jpg");
}

TEST(Annotations, CocoPolygonsAndRle) {
  auto dir = FreshDir("coco");
  Touch(dir / "f1.png");
  Touch(dir / "f2.png");
  nlohmann::json coco = {
      {"images",
       {{{"id", 7}, {"file_name", "f1.png"}, {"width", 4}, {"height", 3}},
        {{"id", 8}, {"file_name", "f2.png"}, {"width", 4}, {"height", 3}}}},
      {"annotations",
       {{{"image_id", 7}, {"category_id", 1}, {"segmentation", {{0, 0, 3, 0, 3, 2}}}},
        {{"image_id", 8},
         {"category_id", 1},
         {"segmentation", {{"size", {3, 4}}, {"counts", {2, 3, 7}}}}},
        {{"image_id", 8},
         {"category_id", 1},
         {"segmentation", {{"size", {3, 4}}, {"counts", EncodeCocoRle({5, 2, 5})}}}}}},
      {"categories", {{{"id", 1}, {"name", "damage"}}}}};
  WriteText(dir / "c.json", coco.dump());
  const auto images = ReadAnnotatedImages(dir / "c.json");
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].polygons.size(), 1u);
  EXPECT_EQ(images[0].expected_width, 4);
  ASSERT_EQ(images[1].rles.size(), 2u);
  EXPECT_EQ(images[1].rles[0].counts, (std::vector<std::uint32_t>{2, 3, 7}));
  EXPECT_EQ(images[1].rles[1].counts, (std::vector<std::uint32_t>{5, 2, 5}));
}

TEST(Annotations, MissingImagesAndEmptyDatasets) {
  auto dir = FreshDir("bad");
  WriteText(dir / "v.json", R"({"x":{"filename":"gone.jpg","regions":[]}})");
  try {
    (void)ReadAnnotatedImages(dir / "v.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("gone.jpg"), std::string::npos);
  }
  WriteText(dir / "e.json", "{}");
  EXPECT_THROW((void)ReadAnnotatedImages(dir / "e.json"), InputError);
  WriteText(dir / "broken.json", "{\"images\": [");
  EXPECT_THROW((void)ReadAnnotatedImages(dir / "broken.json"), InputError);
  // 10^5 levels of nesting: refused while parsing, before a value that deep exists.
  WriteText(dir / "deep.json", "{\"images\": " + std::string(100000, '[') +
                                   std::string(100000, ']') + ", \"annotations\": []}");
  try {
    (void)ReadAnnotatedImages(dir / "deep.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nested deeper than 64 levels"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)ReadAnnotatedImages(dir / "nothing"), InputError);
}

TEST(Annotations, MaskFolder) {
  auto dir = FreshDir("masks");
  std::filesystem::create_directories(dir / "images");
  std::filesystem::create_directories(dir / "masks");
  Touch(dir / "images" / "0001.jpg");
  Touch(dir / "masks" / "0001.png");
  auto images = ReadAnnotatedImages(dir);
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].mask, dir / "masks" / "0001.png");
  Touch(dir / "images" / "0002.png");
  EXPECT_THROW((void)ReadAnnotatedImages(dir), InputError);
}

}  // namespace
}  // namespace jointdq

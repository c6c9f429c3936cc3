#include "reconstruct/exif.h"

#include <gtest/gtest.h>

#include <cmath>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

fs::path JpegWithExif(const std::string& name, const std::function<void(Exiv2::ExifData&)>& tags) {
  const fs::path p = fs::temp_directory_path() / ("jointdq_exif_test_" + name + ".jpg");
  cv::Mat image(300, 400, CV_8UC3, cv::Scalar(90, 120, 150));
  cv::imwrite(p.string(), image);
  auto file = Exiv2::ImageFactory::open(p.string());
  file->readMetadata();
  Exiv2::ExifData exif;
  tags(exif);
  file->setExifData(exif);
  file->writeMetadata();
  return p;
}

TEST(Exif, FocalLengthIn35mmFilmUsesTheDiagonal) {
  const fs::path p = JpegWithExif(
      "f35", [](Exiv2::ExifData& e) { e["Exif.Photo.FocalLengthIn35mmFilm"] = uint16_t(28); });
  const auto f = FocalFromExif(p, 4000, 3000);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->intrinsics.fx, 28 * 5000 / std::hypot(36.0, 24.0), 1e-6);
  EXPECT_EQ(f->intrinsics.fx, f->intrinsics.fy);
  EXPECT_DOUBLE_EQ(f->intrinsics.cx, 1999.5);
  EXPECT_NE(f->source.find("35mm"), std::string::npos);
}

TEST(Exif, FocalPlaneResolutionGivesThePixelPitch) {
  const fs::path p = JpegWithExif("plane", [](Exiv2::ExifData& e) {
    e["Exif.Photo.FocalLength"] = Exiv2::URational(43, 10);             // 4.3 mm
    e["Exif.Photo.FocalPlaneXResolution"] = Exiv2::URational(1000, 1);  // px per cm
    e["Exif.Photo.FocalPlaneResolutionUnit"] = uint16_t(3);
    e["Exif.Photo.FocalLengthIn35mmFilm"] = uint16_t(99);  // ignored: the pitch is better
  });
  const auto f = FocalFromExif(p, 4000, 3000);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->intrinsics.fx, 4.3 * 100, 1e-6);  // 100 px per mm
}

TEST(Exif, NoneOrImplausibleOrUnreadableGivesNothing) {
  const fs::path none =
      JpegWithExif("none", [](Exiv2::ExifData& e) { e["Exif.Image.Make"] = "jointdq"; });
  EXPECT_FALSE(FocalFromExif(none, 4000, 3000).has_value());
  const fs::path tiny = JpegWithExif(
      "tiny", [](Exiv2::ExifData& e) { e["Exif.Photo.FocalLengthIn35mmFilm"] = uint16_t(1); });
  EXPECT_FALSE(FocalFromExif(tiny, 4000, 3000).has_value());
  EXPECT_FALSE(FocalFromExif(fs::temp_directory_path() / "jointdq_exif_missing.jpg", 10, 10));
  const fs::path png = fs::temp_directory_path() / "jointdq_exif_test.png";
  cv::imwrite(png.string(), cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_FALSE(FocalFromExif(png, 10, 10).has_value());
}

// A real camera: the sceaux-castle photos (when the shared data is present) carry EXIF; the
// focal length must agree with their calibration (K.txt, fx = 2905.88 px) within 10%.
TEST(Exif, RealPhotoAgreesWithItsCalibration) {
  const char* source = std::getenv("JOINTDQ_SOURCE_DIR");
  const fs::path dir =
      fs::path(source ? source : ".") / ".." / "shared" / "data" / "sceaux-castle" / "images";
  if (!fs::exists(dir / "100_7100.JPG")) GTEST_SKIP() << "no " << dir;
  const auto f = FocalFromExif(dir / "100_7100.JPG", 2832, 2128);
  ASSERT_TRUE(f.has_value());
  std::printf("sceaux 100_7100.JPG: %.1f px from %s (K.txt 2905.88)\n", f->intrinsics.fx,
              f->source.c_str());
  EXPECT_NEAR(f->intrinsics.fx, 2905.88, 290.0);
}

}  // namespace
}  // namespace jointdq::reconstruct

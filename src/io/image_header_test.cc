#include "io/image_header.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "core/error.h"

namespace jointdq {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path d = fs::temp_directory_path() / "jointdq_image_header_test";
  fs::create_directories(d);
  return d;
}

std::optional<ImageHeaderSize> SizeOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return ReadImageHeaderSize(in);
}

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void Put(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

TEST(ImageHeader, ReadsTheSizeOfEveryAcceptedFormat) {
  const cv::Mat image(37, 53, CV_8UC3, cv::Scalar(10, 200, 30));
  for (const char* ext : {".png", ".jpg", ".bmp", ".webp", ".tif"}) {
    const fs::path p = TempDir() / (std::string("picture") + ext);
    ASSERT_TRUE(cv::imwrite(p.string(), image)) << ext;
    const auto size = SizeOf(p);
    ASSERT_TRUE(size.has_value()) << ext;
    EXPECT_EQ(size->width, 53) << ext;
    EXPECT_EQ(size->height, 37) << ext;
    EXPECT_NO_THROW(CheckImageSize(p)) << ext;
  }
  // Lossless WebP (VP8L) too.
  const fs::path p = TempDir() / "lossless.webp";
  ASSERT_TRUE(cv::imwrite(p.string(), image, {cv::IMWRITE_WEBP_QUALITY, 101}));
  ASSERT_TRUE(SizeOf(p).has_value());
  EXPECT_EQ(SizeOf(p)->width, 53);
}

TEST(ImageHeader, JpegFrameHeaderAfterALargeExifSegment) {
  const fs::path plain = TempDir() / "plain.jpg";
  ASSERT_TRUE(cv::imwrite(plain.string(), cv::Mat(30, 40, CV_8UC3, cv::Scalar::all(128))));
  std::string jpeg = Bytes(plain);
  const std::string exif = "Exif" + std::string(2 + 60000, '\0');
  const size_t length = exif.size() + 2;
  const std::string app1 = std::string("\xFF\xE1", 2) + static_cast<char>(length >> 8) +
                           static_cast<char>(length & 0xFF) + exif;
  jpeg.insert(2, app1);
  std::istringstream in(jpeg);
  const auto size = ReadImageHeaderSize(in);
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(size->width, 40);
  EXPECT_EQ(size->height, 30);
}

TEST(ImageHeader, AHugeClaimedSizeIsRefusedBeforeDecoding) {
  const fs::path small = TempDir() / "small.png";
  ASSERT_TRUE(cv::imwrite(small.string(), cv::Mat(2, 2, CV_8UC3, cv::Scalar::all(0))));
  std::string png = Bytes(small);
  // IHDR width and height (bytes 16-23, big-endian): 100000 x 100000.
  const std::string side("\x00\x01\x86\xA0", 4);
  png.replace(16, 4, side);
  png.replace(20, 4, side);
  const fs::path huge = TempDir() / "huge.png";
  Put(huge, png);
  try {
    CheckImageSize(huge);
    FAIL() << "a 100000 x 100000 picture was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("huge.png"), std::string::npos) << what;
    EXPECT_NE(what.find("100000 x 100000"), std::string::npos) << what;
    EXPECT_NE(what.find("250 megapixels"), std::string::npos) << what;
  }
  // A 4 x 10^9 side is refused without overflowing the product.
  png.replace(16, 4, std::string("\xEE\x6B\x28\x00", 4));
  Put(huge, png);
  EXPECT_THROW(CheckImageSize(huge), InputError);
  png.replace(16, 4, std::string(4, '\0'));
  Put(huge, png);
  EXPECT_THROW(CheckImageSize(huge), InputError);  // a zero side
}

TEST(ImageHeader, UnknownOrCutShortHeadersAreLeftToTheDecoder) {
  for (const std::string& bytes :
       {std::string(), std::string("\x89PNG", 4), std::string("\xFF\xD8\xFF", 3),
        std::string("RIFF\0\0\0\0WEBPVP8 ", 16), std::string("II*\0\x08\0\0\0", 8),
        std::string("not a picture at all")}) {
    std::istringstream in(bytes);
    EXPECT_FALSE(ReadImageHeaderSize(in).has_value());
  }
  const fs::path p = TempDir() / "text.png";
  Put(p, "not a picture");
  EXPECT_NO_THROW(CheckImageSize(p));
  EXPECT_NO_THROW(CheckImageSize(TempDir() / "missing.png"));
}

}  // namespace
}  // namespace jointdq

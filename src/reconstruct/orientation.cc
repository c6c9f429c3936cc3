#include "reconstruct/orientation.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exiv2/exiv2.hpp>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <set>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "io/image_header.h"

namespace jointdq::reconstruct {

namespace fs = std::filesystem;

CameraIntrinsics TurnedIntrinsics(const CameraIntrinsics& k, const PixelTurn& turn) {
  CameraIntrinsics t = k;
  const double w = k.width, h = k.height;
  if (turn.mirrored) t.cx = w - 1 - t.cx;  // x -> w - 1 - x
  const double cx = t.cx, cy = t.cy;
  switch (turn.cw_degrees) {
    case 0:
      break;
    case 90:  // (x, y) -> (h - 1 - y, x)
      t = {k.height, k.width, k.fy, k.fx, h - 1 - cy, cx, k.k1, k.k2};
      break;
    case 180:  // (x, y) -> (w - 1 - x, h - 1 - y)
      t.cx = w - 1 - cx;
      t.cy = h - 1 - cy;
      break;
    case 270:  // (x, y) -> (y, w - 1 - x)
      t = {k.height, k.width, k.fy, k.fx, cy, w - 1 - cx, k.k1, k.k2};
      break;
    default:
      throw std::invalid_argument(fmt::format("a turn of {} degrees", turn.cw_degrees));
  }
  return t;
}

namespace {

// What the orientation plan needs of one picture, read from its header and EXIF only.
struct PictureFacts {
  int width = 0, height = 0;  // stored
  int orientation = 0;        // 0: none
  std::string focal;          // EXIF FocalLength as written ("" when none): zoom or another lens
  std::string camera;         // EXIF Make and Model, for messages
};

std::string ExifText(const Exiv2::ExifData& exif, const char* key) {
  const auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end() || it->count() == 0) return "";
  std::string s = it->toString();
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// Reads the EXIF fields into `facts` (empty strings when the file has no readable EXIF) and
// returns the Orientation tag's value as written, unchecked; std::nullopt when there is none.
std::optional<long> ReadExif(const fs::path& image, PictureFacts& facts) {
  try {
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
    auto file = Exiv2::ImageFactory::open(image.string());
    if (file.get() == nullptr) return std::nullopt;
    file->readMetadata();
    const Exiv2::ExifData& exif = file->exifData();
    if (exif.empty()) return std::nullopt;
    facts.focal = ExifText(exif, "Exif.Photo.FocalLength");
    const std::string make = ExifText(exif, "Exif.Image.Make");
    const std::string model = ExifText(exif, "Exif.Image.Model");
    facts.camera = make.empty() || model.rfind(make, 0) == 0 ? model : make + " " + model;
    const auto it = exif.findKey(Exiv2::ExifKey("Exif.Image.Orientation"));
    if (it == exif.end() || it->count() == 0) return std::nullopt;
    return it->toLong(0);
  } catch (const std::exception&) {
    return std::nullopt;  // no readable EXIF: shown as stored
  }
}

int CheckedOrientation(const fs::path& image, std::optional<long> value) {
  if (!value) return 0;
  if (*value < 1 || *value > 8) {
    throw FileError(image, fmt::format("EXIF orientation {} is not one of 1-8 (a damaged tag): "
                                       "remove the tag or correct it",
                                       *value));
  }
  return static_cast<int>(*value);
}

int ReadExifOrientationOf(const fs::path& image, PictureFacts& facts) {
  return CheckedOrientation(image, ReadExif(image, facts));
}

PictureFacts ReadFacts(const fs::path& image) {
  PictureFacts facts;
  std::ifstream in(image, std::ios::binary);
  const std::optional<ImageHeaderSize> size = in ? ReadImageHeaderSize(in) : std::nullopt;
  if (!size) throw FileError(image, "cannot read the picture's header (corrupt or unsupported)");
  facts.width = static_cast<int>(size->width);
  facts.height = static_cast<int>(size->height);
  facts.orientation = ReadExifOrientationOf(image, facts);
  return facts;
}

template <typename Key>
Key MostCommon(const std::vector<Key>& keys) {
  std::map<Key, int> count;
  for (const Key& k : keys) ++count[k];
  Key best = keys.front();  // ties: the earliest frame's
  for (const Key& k : keys) {
    if (count[k] > count[best]) best = k;
  }
  return best;
}

std::string SizeText(int w, int h) { return fmt::format("{}x{}", w, h); }

}  // namespace

int ReadExifOrientation(const fs::path& image) {
  PictureFacts facts;
  return ReadExifOrientationOf(image, facts);
}

OrientedFrames OrientFrames(const std::vector<fs::path>& images, const fs::path& out_dir,
                            int threads) {
  OrientedFrames out;
  if (images.empty()) return out;
  const int n = static_cast<int>(images.size());
  std::vector<PictureFacts> facts(n);
  for (int i = 0; i < n; ++i) facts[i] = ReadFacts(images[i]);

  // The camera: the most common stored size and, among the frames stored at it, their
  // orientation (when they all share one) and the most common focal length.
  std::vector<std::pair<int, int>> sizes;
  for (const PictureFacts& f : facts) sizes.emplace_back(f.width, f.height);
  const auto [w, h] = MostCommon(sizes);
  std::vector<int> orientations;
  std::vector<std::string> focals;
  for (const PictureFacts& f : facts) {
    if (f.width != w || f.height != h) continue;
    orientations.push_back(std::max(1, f.orientation));
    focals.push_back(f.focal);
  }
  const bool one_orientation = std::all_of(orientations.begin(), orientations.end(),
                                           [&](int o) { return o == orientations.front(); });
  const std::string focal = MostCommon(focals);
  // All held one way: shown as their tag says. Held either way: the sensor's own orientation,
  // the pixels as stored, so that every frame is the same picture of the sensor whichever way
  // the phone was held (turned as the majority instead, the frames would be the same camera
  // too, but each step would see different pixels than for the same photos held one way).
  const PixelTurn reference =
      one_orientation ? TurnForExifOrientation(orientations.front()) : PixelTurn{};

  out.sensor_turn = reference;
  bool in_place = true;
  out.orientation.resize(n);
  for (int i = 0; i < n; ++i) {
    const PictureFacts& f = facts[i];
    FrameOrientation& o = out.orientation[i];
    o.source = images[i];
    o.stored_width = f.width;
    o.stored_height = f.height;
    o.exif_orientation = f.orientation;
    const PixelTurn own = TurnForExifOrientation(std::max(1, f.orientation));
    if (!f.focal.empty() && !focal.empty() && f.focal != focal) {
      throw FileError(images[i],
                      fmt::format("was taken at focal length {} (EXIF), the other frames at {}: "
                                  "a zoomed shot or another lens is another camera; reconstruct "
                                  "from the photos of one lens at one zoom",
                                  f.focal, focal));
    }
    if (f.width == w && f.height == h) {
      o.turn = reference;  // the same turn of the same sensor as every other frame
    } else if (f.width == h && f.height == w) {
      if (!own.SwapsSides()) {
        throw FileError(
            images[i],
            fmt::format("is stored {}, the other frames {}, and no EXIF orientation says which "
                        "way it was turned: turn it back to {} (or leave it out)",
                        SizeText(f.width, f.height), SizeText(w, h), SizeText(w, h)));
      }
      o.turn = ThenTurn(own, reference);  // back to the sensor's pixels, then as the others
    } else {
      const std::string camera = f.camera.empty() ? "" : " (" + f.camera + ")";
      throw FileError(images[i],
                      fmt::format("is {}{}, the other frames {}: all frames must come from one "
                                  "camera at one size (either way up)",
                                  SizeText(f.width, f.height), camera, SizeText(w, h)));
    }
    // A reader honouring EXIF (OpenCV's, for JPEG) shows the file turned by its own tag; any
    // other file is read as stored.
    std::string ext = images[i].extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    const bool reader_turns = ext == ".jpg" || ext == ".jpeg";
    const PixelTurn as_read = reader_turns ? own : PixelTurn{};
    // Other formats with a tag are turned here whatever their reader would do.
    if (o.turn != as_read || (!reader_turns && f.orientation > 1)) in_place = false;
  }
  if (in_place) {
    out.frames = images;
    return out;
  }

  std::set<std::string> stems;
  for (const fs::path& p : images) {
    if (!stems.insert(p.stem().string()).second) {
      throw FileError(p, "another picture of the folder has the same name: rename one of them");
    }
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw FileError(out_dir, "cannot create the folder: " + ec.message());
  out.frames.resize(n);
  ParallelFor(n, threads, [&](int i) {
    CheckImageSize(images[i]);
    const cv::Mat stored =
        cv::imread(images[i].string(), cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    if (stored.empty()) {
      throw FileError(images[i], "cannot decode the image (corrupt or unsupported format)");
    }
    std::vector<std::uint8_t> png;
    if (!cv::imencode(".png", ApplyTurn(stored, out.orientation[i].turn), png)) {
      throw FileError(images[i], "cannot encode the turned frame");
    }
    const fs::path dest = out_dir / (images[i].stem().string() + ".png");
    WriteFileAtomically(dest, [&](std::ostream& file) {
      file.write(reinterpret_cast<const char*>(png.data()),
                 static_cast<std::streamsize>(png.size()));
    });
    out.frames[i] = dest;
    out.orientation[i].rewritten = true;
  });
  return out;
}

OrientedFrames VideoOrientedFrames(const fs::path& video, std::vector<fs::path> frames) {
  OrientedFrames out;
  int rotation = 0;
  {
    cv::VideoCapture cap(video.string(), cv::CAP_FFMPEG);
    if (cap.isOpened()) {
      rotation =
          ((static_cast<int>(std::lround(cap.get(cv::CAP_PROP_ORIENTATION_META))) % 360) + 360) %
          360;
      if (rotation % 90 != 0) rotation = 0;
    }
  }
  int width = 0, height = 0;
  if (!frames.empty()) {
    std::ifstream in(frames.front(), std::ios::binary);
    if (const auto size = ReadImageHeaderSize(in)) {
      width = static_cast<int>(size->width);
      height = static_cast<int>(size->height);
    }
  }
  if (rotation == 90 || rotation == 270) std::swap(width, height);  // as the video stores them
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameOrientation o;
    o.source = video;
    o.stored_width = width;
    o.stored_height = height;
    o.video_rotation_deg = rotation;
    o.turn = {rotation, false};
    out.orientation.push_back(o);
  }
  out.sensor_turn = {rotation, false};
  out.frames = std::move(frames);
  return out;
}

}  // namespace jointdq::reconstruct

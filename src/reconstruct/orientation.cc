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
  std::string focal;          // EXIF FocalLength in mm, "4.25" ("" when none): zoom or another lens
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
    const auto focal = exif.findKey(Exiv2::ExifKey("Exif.Photo.FocalLength"));
    if (focal != exif.end() && focal->count() > 0) {
      const float mm = focal->toFloat(0);
      if (std::isfinite(mm) && mm > 0)
        facts.focal = fmt::format("{:g}", std::round(mm * 100) / 100);
    }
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

// One camera per sensor size (either way up) and EXIF focal length, numbered in the order of
// their first frames. A frame without an EXIF focal length joins the camera of its size with
// the most frames; alone at its size it is refused (nothing could calibrate it).
std::vector<int> AssignCameras(const std::vector<fs::path>& images,
                               const std::vector<PictureFacts>& facts,
                               std::vector<std::string>& labels) {
  const int n = static_cast<int>(images.size());
  using Sides = std::pair<int, int>;  // longer, shorter
  auto sides = [&](int i) {
    return Sides(std::max(facts[i].width, facts[i].height),
                 std::min(facts[i].width, facts[i].height));
  };
  std::vector<std::pair<Sides, std::string>> keys;  // per camera
  std::vector<int> size_of_camera;
  std::vector<int> camera(n, -1);
  auto camera_for = [&](const Sides& s, const std::string& focal) {
    for (size_t c = 0; c < keys.size(); ++c) {
      if (keys[c].first == s && keys[c].second == focal) return static_cast<int>(c);
    }
    keys.emplace_back(s, focal);
    size_of_camera.push_back(0);
    return static_cast<int>(keys.size()) - 1;
  };
  for (int i = 0; i < n; ++i) {
    if (facts[i].focal.empty()) continue;
    camera[i] = camera_for(sides(i), facts[i].focal);
    ++size_of_camera[static_cast<size_t>(camera[i])];
  }
  for (int i = 0; i < n; ++i) {
    if (camera[i] >= 0) continue;
    int best = -1;
    for (size_t c = 0; c < keys.size(); ++c) {
      if (keys[c].first == sides(i) &&
          (best < 0 || size_of_camera[c] > size_of_camera[static_cast<size_t>(best)])) {
        best = static_cast<int>(c);
      }
    }
    camera[i] = best >= 0 ? best : camera_for(sides(i), "");
    ++size_of_camera[static_cast<size_t>(camera[i])];
  }
  for (int i = 0; keys.size() > 1 && i < n; ++i) {
    if (facts[i].focal.empty() && size_of_camera[static_cast<size_t>(camera[i])] == 1) {
      throw FileError(images[i],
                      fmt::format("is {} and no other frame has that size, and it carries no "
                                  "EXIF focal length: a camera of one frame cannot be "
                                  "calibrated; leave it out, or add frames from its camera",
                                  SizeText(facts[i].width, facts[i].height)));
    }
  }
  // Numbered by first frame.
  std::vector<int> renumber(keys.size(), -1);
  int next = 0;
  for (int i = 0; i < n; ++i) {
    int& r = renumber[static_cast<size_t>(camera[i])];
    if (r < 0) r = next++;
  }
  labels.assign(keys.size(), "");
  for (int i = 0; i < n; ++i) {
    const int old = camera[i];
    camera[i] = renumber[static_cast<size_t>(old)];
    std::string& label = labels[static_cast<size_t>(camera[i])];
    if (!label.empty()) continue;
    const PictureFacts& f = facts[i];
    label = fmt::format("{}{}{}", f.camera.empty() ? "" : f.camera + ", ",
                        f.focal.empty() ? "" : f.focal + " mm, ",
                        SizeText(keys[static_cast<size_t>(old)].first.first,
                                 keys[static_cast<size_t>(old)].first.second));
  }
  return camera;
}

// Orients the frames `members` of one camera (writing their entries of `orientation`) and
// returns the turn from the camera's stored pixels to its frames. The camera's size is the most
// common stored size among them. When all frames stored at it carry one EXIF orientation (all
// held one way) they are turned as it says, as a viewer shows them. When they carry several
// (held either way), every frame is used as the sensor stored it: the same picture of the
// sensor whichever way the phone was held (turned as the majority instead, the frames would be
// one camera too, but each step would see other pixels than for the same photos held one way).
// Clears `in_place` when a frame must be turned otherwise than its reader would show it.
PixelTurn OrientCamera(const std::vector<fs::path>& images, const std::vector<PictureFacts>& facts,
                       const std::vector<int>& members, std::vector<FrameOrientation>& orientation,
                       bool& in_place) {
  std::vector<std::pair<int, int>> sizes;
  for (int i : members) sizes.emplace_back(facts[i].width, facts[i].height);
  const auto [w, h] = MostCommon(sizes);
  std::vector<int> orientations;
  for (int i : members) {
    if (facts[i].width == w && facts[i].height == h)
      orientations.push_back(std::max(1, facts[i].orientation));
  }
  const bool one_orientation = std::all_of(orientations.begin(), orientations.end(),
                                           [&](int o) { return o == orientations.front(); });
  const PixelTurn reference =
      one_orientation ? TurnForExifOrientation(orientations.front()) : PixelTurn{};
  for (int i : members) {
    const PictureFacts& f = facts[i];
    FrameOrientation& o = orientation[static_cast<size_t>(i)];
    o.source = images[i];
    o.stored_width = f.width;
    o.stored_height = f.height;
    o.exif_orientation = f.orientation;
    const PixelTurn own = TurnForExifOrientation(std::max(1, f.orientation));
    if (f.width == w && f.height == h) {
      o.turn = reference;  // the same turn of the same sensor as every other frame
    } else {
      if (!own.SwapsSides()) {
        throw FileError(
            images[i],
            fmt::format("is stored {}, the other frames of its camera {}, and no EXIF "
                        "orientation says which way it was turned: turn it back to {} (or "
                        "leave it out)",
                        SizeText(f.width, f.height), SizeText(w, h), SizeText(w, h)));
      }
      o.turn = ThenTurn(own, reference);  // back to the sensor's pixels, then as the others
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
  return reference;
}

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

  out.camera_of_frame = AssignCameras(images, facts, out.camera_labels);
  out.orientation.resize(n);
  bool in_place = true;
  for (int c = 0; c < out.NumCameras(); ++c) {
    std::vector<int> members;
    for (int i = 0; i < n; ++i) {
      if (out.camera_of_frame[i] == c) members.push_back(i);
    }
    const PixelTurn reference = OrientCamera(images, facts, members, out.orientation, in_place);
    if (c == 0) out.sensor_turn = reference;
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

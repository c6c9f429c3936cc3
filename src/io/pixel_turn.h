// Turns and mirrors of a picture's pixels in quarter turns: how EXIF orientation tags and video
// rotation metadata say to show stored pixels (reconstruct/orientation.h brings a camera's
// frames to one orientation with them).
#pragma once

namespace cv {
class Mat;
}

namespace jointdq {

// A turn of a picture's pixels: mirrored left-right first (when `mirrored`), then turned
// clockwise by `cw_degrees` (0, 90, 180 or 270).
struct PixelTurn {
  int cw_degrees = 0;
  bool mirrored = false;

  [[nodiscard]] bool Identity() const { return cw_degrees == 0 && !mirrored; }
  [[nodiscard]] bool SwapsSides() const { return cw_degrees == 90 || cw_degrees == 270; }
  // The turn that undoes this one.
  [[nodiscard]] PixelTurn Inverse() const {
    return {mirrored ? cw_degrees : (360 - cw_degrees) % 360, mirrored};
  }
  friend bool operator==(const PixelTurn& a, const PixelTurn& b) {
    return a.cw_degrees == b.cw_degrees && a.mirrored == b.mirrored;
  }
  friend bool operator!=(const PixelTurn& a, const PixelTurn& b) { return !(a == b); }
};

// The turn that shows stored pixels upright for EXIF Orientation 1-8 (TIFF 6.0 / EXIF 2.3).
// Throws std::invalid_argument for any other value.
[[nodiscard]] PixelTurn TurnForExifOrientation(int orientation);

// `first`, then `then`.
[[nodiscard]] PixelTurn ThenTurn(const PixelTurn& first, const PixelTurn& then);

// `image` turned (a new matrix; the input is not changed).
[[nodiscard]] cv::Mat ApplyTurn(const cv::Mat& image, const PixelTurn& turn);

}  // namespace jointdq

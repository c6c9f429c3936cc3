#include "io/pixel_turn.h"

#include <fmt/core.h>

#include <opencv2/core.hpp>
#include <stdexcept>

namespace jointdq {

PixelTurn TurnForExifOrientation(int orientation) {
  switch (orientation) {
    case 1:
      return {0, false};
    case 2:
      return {0, true};  // mirrored left-right
    case 3:
      return {180, false};  // upside down
    case 4:
      return {180, true};  // mirrored top-bottom
    case 5:
      return {270, true};  // transposed
    case 6:
      return {90, false};  // the phone held upright (home button below)
    case 7:
      return {90, true};  // transversed
    case 8:
      return {270, false};  // the phone held upright, home button above
    default:
      throw std::invalid_argument(fmt::format("EXIF orientation {}", orientation));
  }
}

PixelTurn ThenTurn(const PixelTurn& first, const PixelTurn& then) {
  // A turn is R^r M^m (mirror, then rotate). Moving `then`'s mirror past `first`'s rotation
  // reverses that rotation: M R^r = R^-r M.
  const int carried = then.mirrored ? (360 - first.cw_degrees) % 360 : first.cw_degrees;
  return {(then.cw_degrees + carried) % 360, first.mirrored != then.mirrored};
}

cv::Mat ApplyTurn(const cv::Mat& image, const PixelTurn& turn) {
  cv::Mat out;  // not `= image`: flip would then write into the caller's pixels
  if (turn.mirrored) {
    cv::flip(image, out, 1);
  } else {
    out = image;
  }
  cv::Mat turned;
  switch (turn.cw_degrees) {
    case 0:
      return turn.mirrored ? out : image.clone();
    case 90:
      cv::rotate(out, turned, cv::ROTATE_90_CLOCKWISE);
      break;
    case 180:
      cv::rotate(out, turned, cv::ROTATE_180);
      break;
    case 270:
      cv::rotate(out, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
      break;
    default:
      throw std::invalid_argument(fmt::format("a turn of {} degrees", turn.cw_degrees));
  }
  return turned;
}

}  // namespace jointdq

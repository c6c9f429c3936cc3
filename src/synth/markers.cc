#include "synth/markers.h"

#include <opencv2/aruco.hpp>

namespace jointdq::synth {

int Tag36h11Count() {
  return cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11)->bytesList.rows;
}

std::vector<std::uint8_t> Tag36h11Bits(int id) {
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  cv::Mat img;
  dict->drawMarker(id, 8, img, 1);  // one pixel per cell
  std::vector<std::uint8_t> bits(64);
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 8; ++c) bits[r * 8 + c] = img.at<std::uint8_t>(r, c) > 127 ? 1 : 0;
  }
  return bits;
}

}  // namespace jointdq::synth

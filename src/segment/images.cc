#include "segment/images.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/error.h"
#include "io/image_header.h"

namespace jointdq::segment {
cv::Mat ReadImageBgr(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path, "no such image");
  CheckImageSize(path);
  // IMREAD_COLOR applies the EXIF orientation and converts grey to three channels.
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (image.empty())
    throw FileError(path, "cannot decode the image (corrupt or unsupported format)");
  return image;
}

cv::Size WorkingSize(cv::Size s, int working_size) {
  const double scale = static_cast<double>(working_size) / std::max(s.width, s.height);
  return {std::max(1, static_cast<int>(std::lround(s.width * scale))),
          std::max(1, static_cast<int>(std::lround(s.height * scale)))};
}

torch::Tensor ToInputTensor(const std::vector<cv::Mat>& images) {
  const cv::Size size = images.front().size();
  const int h = PadTo32(size.height), w = PadTo32(size.width);
  torch::Tensor batch = torch::zeros({static_cast<int64_t>(images.size()), 3, h, w});
  for (size_t n = 0; n < images.size(); ++n) {
    cv::Mat rgb;
    cv::cvtColor(images[n], rgb, cv::COLOR_BGR2RGB);
    cv::Mat f;
    rgb.convertTo(f, CV_32FC3, 1.0 / (255.0 * 0.25), -0.5 / 0.25);  // (v/255 - 0.5) / 0.25
    torch::Tensor t = torch::from_blob(f.data, {size.height, size.width, 3}, torch::kFloat32);
    batch[n].narrow(1, 0, size.height).narrow(2, 0, size.width).copy_(t.permute({2, 0, 1}));
  }
  return batch;
}

torch::Tensor ToTargetTensor(const std::vector<cv::Mat>& masks) {
  const cv::Size size = masks.front().size();
  const int h = PadTo32(size.height), w = PadTo32(size.width);
  torch::Tensor batch = torch::zeros({static_cast<int64_t>(masks.size()), 1, h, w});
  for (size_t n = 0; n < masks.size(); ++n) {
    cv::Mat f;
    cv::Mat binary = masks[n] > 0;
    binary.convertTo(f, CV_32F, 1.0 / 255.0);
    torch::Tensor t = torch::from_blob(f.data, {size.height, size.width}, torch::kFloat32);
    batch[n][0].narrow(0, 0, size.height).narrow(1, 0, size.width).copy_(t);
  }
  return batch;
}

}  // namespace jointdq::segment

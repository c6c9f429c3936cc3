#include "reconstruct/features.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/parallel.h"

namespace jointdq::reconstruct {

void FeatureOptions::Check() const {
  if (max_image_size < 64) throw InputError("--max-image-size must be at least 64 px");
  if (max_features < 100) throw InputError("--features must be at least 100");
  if (!(contrast_threshold > 0)) throw InputError("the SIFT contrast threshold must be > 0");
}

void MatchOptions::Check() const {
  if (!(ratio > 0 && ratio < 1)) throw InputError("the matching ratio test must be in (0, 1)");
  if (window < 1) throw InputError("--window must be at least 1");
  if (min_inliers < 5) throw InputError("a matched pair needs at least 5 inliers");
  if (!(ransac_px > 0)) throw InputError("the matching RANSAC threshold must be > 0 px");
  if (flann_checks < 1) throw InputError("the matching's k-d forest needs at least 1 check");
}

FrameFeatures ExtractFeatures(const cv::Mat& bgr, const FeatureOptions& options) {
  options.Check();
  FrameFeatures f;
  f.width = bgr.cols;
  f.height = bgr.rows;
  const int longer = std::max(bgr.cols, bgr.rows);
  f.working_scale =
      longer > options.max_image_size ? static_cast<double>(options.max_image_size) / longer : 1.0;
  cv::Mat gray, small;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  if (f.working_scale < 1) {
    cv::resize(gray, small, cv::Size(), f.working_scale, f.working_scale, cv::INTER_AREA);
  } else {
    small = gray;
  }
  const cv::Ptr<cv::SIFT> sift =
      cv::SIFT::create(options.max_features, 3, options.contrast_threshold, 10, 1.6);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  sift->detectAndCompute(small, cv::noArray(), kps, desc);
  if (static_cast<int>(kps.size()) > options.max_features) {
    // SIFT may return a few more than asked for (ties); keep the strongest.
    std::vector<int> order(kps.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return kps[a].response > kps[b].response; });
    order.resize(options.max_features);
    std::vector<cv::KeyPoint> k2;
    cv::Mat d2(static_cast<int>(order.size()), desc.cols, desc.type());
    for (size_t i = 0; i < order.size(); ++i) {
      k2.push_back(kps[order[i]]);
      desc.row(order[i]).copyTo(d2.row(static_cast<int>(i)));
    }
    kps = std::move(k2);
    desc = d2;
  }
  // RootSIFT: L1-normalise, then square root (Arandjelovic & Zisserman 2012).
  for (int r = 0; r < desc.rows; ++r) {
    float* row = desc.ptr<float>(r);
    double sum = 0;
    for (int c = 0; c < desc.cols; ++c) sum += std::abs(row[c]);
    const double inv = sum > 0 ? 1.0 / sum : 0;
    for (int c = 0; c < desc.cols; ++c) row[c] = static_cast<float>(std::sqrt(row[c] * inv));
  }
  f.descriptors = desc;
  const double inv_scale = 1.0 / f.working_scale;
  for (const cv::KeyPoint& k : kps) {
    const Eigen::Vector2d uv((k.pt.x + 0.5) * inv_scale - 0.5, (k.pt.y + 0.5) * inv_scale - 0.5);
    f.keypoints.push_back(uv);
    const int x = std::clamp(static_cast<int>(std::lround(uv.x())), 0, bgr.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(uv.y())), 0, bgr.rows - 1);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
    f.colors.push_back(Rgb8{c[2], c[1], c[0]});
  }
  return f;
}

namespace {

// Ratio-test matches of every query row: best[q] = train index or -1.
std::vector<int> RatioMatches(cv::flann::Index& train_index, const cv::Mat& query, double ratio,
                              int checks) {
  std::vector<int> best(query.rows, -1);
  if (query.rows == 0) return best;
  cv::Mat indices, dists;
  train_index.knnSearch(query, indices, dists, 2, cv::flann::SearchParams(checks));
  const double r2 = ratio * ratio;  // distances are squared L2
  for (int q = 0; q < query.rows; ++q) {
    const float d0 = dists.at<float>(q, 0), d1 = dists.at<float>(q, 1);
    if (d0 < r2 * d1) best[q] = indices.at<int>(q, 0);
  }
  return best;
}

}  // namespace

std::vector<PairMatches> MatchFrames(const std::vector<FrameFeatures>& features,
                                     const FrameCameras& cameras, const MatchOptions& options,
                                     int threads) {
  options.Check();
  const int n = static_cast<int>(features.size());
  if (!cameras.Valid() || cameras.NumFrames() != n) {
    throw std::invalid_argument("MatchFrames: a camera for every frame");
  }
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i) {
    const int last = options.exhaustive ? n - 1 : std::min(n - 1, i + options.window);
    for (int j = i + 1; j <= last; ++j) pairs.emplace_back(i, j);
  }
  // One k-d forest per frame, built once (4 randomised trees). The trees and RANSAC draw from
  // OpenCV's per-thread generator, whose state would depend on which worker ran what before:
  // it is seeded per frame and per pair, so a re-run gives the same matches.
  std::vector<std::unique_ptr<cv::flann::Index>> index(n);
  ParallelFor(n, threads, [&](int i) {
    if (features[i].descriptors.rows < 2) return;
    cv::theRNG() = cv::RNG(0x5eed0000u + static_cast<std::uint64_t>(i));
    index[i] = std::make_unique<cv::flann::Index>(features[i].descriptors,
                                                  cv::flann::KDTreeIndexParams(4));
  });
  std::vector<PairMatches> result(pairs.size());
  std::vector<char> keep(pairs.size(), 0);
  ParallelFor(static_cast<int>(pairs.size()), threads, [&](int p) {
    const auto [i, j] = pairs[p];
    if (!index[i] || !index[j]) return;
    const std::vector<int> ij =
        RatioMatches(*index[j], features[i].descriptors, options.ratio, options.flann_checks);
    const std::vector<int> ji =
        RatioMatches(*index[i], features[j].descriptors, options.ratio, options.flann_checks);
    std::vector<std::pair<int, int>> mutual;
    for (int a = 0; a < static_cast<int>(ij.size()); ++a) {
      if (ij[a] >= 0 && ji[ij[a]] == a) mutual.emplace_back(a, ij[a]);
    }
    if (static_cast<int>(mutual.size()) < options.min_inliers) return;
    // Both frames' points as frame i's camera, without distortion, would see them.
    const CameraIntrinsics& ki = cameras.ForFrame(i);
    const CameraIntrinsics& kj = cameras.ForFrame(j);
    const cv::Mat k = (cv::Mat_<double>(3, 3) << ki.fx, 0, ki.cx, 0, ki.fy, ki.cy, 0, 0, 1);
    std::vector<cv::Point2d> pi, pj;
    for (const auto& [a, b] : mutual) {
      const Eigen::Vector2d ua = ki.Undistort(features[i].keypoints[a]);
      const Eigen::Vector2d ub = UndistortInto(kj, ki, features[j].keypoints[b]);
      pi.emplace_back(ua.x(), ua.y());
      pj.emplace_back(ub.x(), ub.y());
    }
    cv::Mat mask;
    const double thr = options.ransac_px / features[i].working_scale;
    cv::theRNG() = cv::RNG(0x9a170000u + static_cast<std::uint64_t>(i) * 1000003u +
                           static_cast<std::uint64_t>(j));
    const cv::Mat e = cv::findEssentialMat(pi, pj, k, cv::RANSAC, 0.999, thr, mask);
    if (e.empty()) return;
    PairMatches& out = result[p];
    out.i = i;
    out.j = j;
    for (size_t m = 0; m < mutual.size(); ++m) {
      if (mask.at<unsigned char>(static_cast<int>(m))) out.matches.push_back(mutual[m]);
    }
    keep[p] = static_cast<int>(out.matches.size()) >= options.min_inliers;
  });
  std::vector<PairMatches> verified;
  for (size_t p = 0; p < pairs.size(); ++p) {
    if (keep[p]) verified.push_back(std::move(result[p]));
  }
  return verified;
}

}  // namespace jointdq::reconstruct

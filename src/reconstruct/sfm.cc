#include "reconstruct/sfm.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"
#include "reconstruct/bundle_adjustment.h"

namespace jointdq::reconstruct {

int Reconstruction::NumRegistered() const {
  int n = 0;
  for (const auto& p : cam_from_world) n += p.has_value();
  return n;
}

int Reconstruction::NumPoints() const {
  int n = 0;
  for (const Track& t : tracks) n += t.triangulated;
  return n;
}

double Reconstruction::MeanReprojectionError(int* count) const {
  double sum = 0;
  int n = 0;
  for (const Track& t : tracks) {
    if (!t.triangulated) continue;
    for (size_t o = 0; o < t.observations.size(); ++o) {
      const Observation& ob = t.observations[o];
      if (t.rejected[o] || !cam_from_world[ob.frame]) continue;
      const Eigen::Vector3d pc = *cam_from_world[ob.frame] * t.xyz;
      sum += (cameras.ForFrame(ob.frame).Project(pc) - keypoints[ob.frame][ob.keypoint]).norm();
      ++n;
    }
  }
  if (count) *count = n;
  return n > 0 ? sum / n : 0;
}

void Reconstruction::Transform(const Similarity3& s) {
  for (auto& p : cam_from_world) {
    if (p) p = s.ApplyToPose(*p);
  }
  for (Track& t : tracks) {
    if (t.triangulated) t.xyz = s.Apply(t.xyz);
  }
}

namespace {

// Union-find over (frame, keypoint) to build tracks from pairwise matches.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  size_t Find(size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Union(size_t a, size_t b) { parent_[Find(a)] = Find(b); }

 private:
  std::vector<size_t> parent_;
};

std::vector<Track> BuildTracks(const std::vector<FrameFeatures>& features,
                               const std::vector<PairMatches>& pairs) {
  std::vector<size_t> offset(features.size() + 1, 0);
  for (size_t f = 0; f < features.size(); ++f) {
    offset[f + 1] = offset[f] + features[f].keypoints.size();
  }
  DisjointSets sets(offset.back());
  std::vector<char> matched(offset.back(), 0);
  for (const PairMatches& p : pairs) {
    for (const auto& [a, b] : p.matches) {
      sets.Union(offset[p.i] + a, offset[p.j] + b);
      matched[offset[p.i] + a] = matched[offset[p.j] + b] = 1;
    }
  }
  std::vector<int> track_of(offset.back(), -1);
  std::vector<Track> tracks;
  for (size_t f = 0; f < features.size(); ++f) {
    for (size_t k = 0; k < features[f].keypoints.size(); ++k) {
      const size_t id = offset[f] + k;
      if (!matched[id]) continue;
      const size_t root = sets.Find(id);
      if (track_of[root] < 0) {
        track_of[root] = static_cast<int>(tracks.size());
        tracks.emplace_back();
        tracks.back().color = features[f].colors[k];
      }
      tracks[track_of[root]].observations.push_back({static_cast<int>(f), static_cast<int>(k)});
    }
  }
  // A track seeing one frame twice is ambiguous: drop it.
  std::vector<Track> clean;
  for (Track& t : tracks) {
    bool ok = t.observations.size() >= 2;
    for (size_t a = 1; ok && a < t.observations.size(); ++a) {
      ok = t.observations[a].frame != t.observations[a - 1].frame;  // sorted by frame
    }
    if (ok) {
      t.rejected.assign(t.observations.size(), 0);
      clean.push_back(std::move(t));
    }
  }
  return clean;
}

class Mapper {
 public:
  Mapper(const std::vector<FrameFeatures>& features, const std::vector<PairMatches>& pairs,
         const FrameCameras& cameras, const SfmOptions& options, SfmStats* stats)
      : features_(features), pairs_(pairs), options_(options), stats_(stats) {
    rec_.cameras = cameras;
    rec_.cam_from_world.resize(features.size());
    for (const FrameFeatures& f : features) rec_.keypoints.push_back(f.keypoints);
    rec_.tracks = BuildTracks(features, pairs);
    tracks_of_frame_.resize(features.size());
    for (size_t t = 0; t < rec_.tracks.size(); ++t) {
      for (const Observation& o : rec_.tracks[t].observations) {
        tracks_of_frame_[o.frame].push_back(static_cast<int>(t));
      }
    }
  }

  Reconstruction Run() {
    Initialize();
    const int n = static_cast<int>(features_.size());
    int last_global = rec_.NumRegistered();
    std::vector<char> failed(n, 0);
    while (true) {
      // The unregistered frame that sees most triangulated points.
      int best = -1, best_count = 0;
      for (int f = 0; f < n; ++f) {
        if (rec_.cam_from_world[f] || failed[f]) continue;
        int c = 0;
        for (int t : tracks_of_frame_[f]) c += rec_.tracks[t].triangulated;
        if (c > best_count) {
          best = f;
          best_count = c;
        }
      }
      if (best < 0 || best_count < options_.min_pnp_inliers) break;
      if (!RegisterFrame(best)) {
        failed[best] = 1;
        continue;
      }
      std::fill(failed.begin(), failed.end(), 0);  // new points may help a frame that failed
      TriangulateFrame(best);
      if (options_.on_registered) options_.on_registered(rec_.NumRegistered());
      const int reg = rec_.NumRegistered();
      if (reg <= 8 || reg >= last_global * 1.25) {
        Bundle(false, 30);
        last_global = reg;
      }
    }
    // Final adjustments: intrinsics free if asked, outliers out, points retriangulated.
    for (int round = 0; round < 2; ++round) {
      Bundle(true, 100);
      RetriangulateAll();
    }
    Bundle(true, 100);
    return std::move(rec_);
  }

 private:
  Eigen::Vector2d Normalised(int frame, int kp) const {
    return rec_.cameras.ForFrame(frame).Unproject(rec_.keypoints[frame][kp]);
  }

  // Reprojection error (px) of observation o of track t under the current poses.
  double Error(const Track& t, size_t o) const {
    const Observation& ob = t.observations[o];
    const Eigen::Vector3d pc = *rec_.cam_from_world[ob.frame] * t.xyz;
    if (pc.z() <= 0) return 1e9;
    return (rec_.cameras.ForFrame(ob.frame).Project(pc) - rec_.keypoints[ob.frame][ob.keypoint])
        .norm();
  }

  // Triangulates track t from its registered, non-rejected observations; true on success.
  bool TryTriangulate(Track& t) {
    std::vector<size_t> use;
    for (size_t o = 0; o < t.observations.size(); ++o) {
      if (!t.rejected[o] && rec_.cam_from_world[t.observations[o].frame]) use.push_back(o);
    }
    if (use.size() < 2) return false;
    for (int attempt = 0; attempt < 2; ++attempt) {
      std::vector<Pose> poses;
      std::vector<Eigen::Vector2d> xs;
      std::vector<Eigen::Vector3d> centers;
      for (size_t o : use) {
        const Observation& ob = t.observations[o];
        poses.push_back(*rec_.cam_from_world[ob.frame]);
        xs.push_back(Normalised(ob.frame, ob.keypoint));
        centers.push_back(CameraCenter(poses.back()));
      }
      const Eigen::Vector3d x = TriangulateDlt(poses, xs);
      if (!x.allFinite()) return false;
      if (MaxTriangulationAngle(centers, x) < options_.min_triangulation_deg * M_PI / 180) {
        return false;
      }
      t.xyz = x;
      std::vector<size_t> good;
      for (size_t o : use) {
        if (Error(t, o) <= options_.max_reprojection_px) good.push_back(o);
      }
      if (good.size() == use.size()) {
        t.triangulated = true;
        return true;
      }
      if (good.size() < 2) return false;
      use = good;  // once more without the outliers
    }
    return false;
  }

  void TriangulateFrame(int frame) {
    for (int ti : tracks_of_frame_[frame]) {
      Track& t = rec_.tracks[ti];
      if (t.triangulated) {
        // Reject this frame's observation if it disagrees with the point.
        for (size_t o = 0; o < t.observations.size(); ++o) {
          if (t.observations[o].frame == frame && Error(t, o) > options_.max_reprojection_px) {
            t.rejected[o] = 1;
          }
        }
      } else {
        TryTriangulate(t);
      }
    }
  }

  void RetriangulateAll() {
    for (Track& t : rec_.tracks) {
      if (!t.triangulated) TryTriangulate(t);
    }
  }

  void Bundle(bool final_round, int iterations) {
    const auto t0 = std::chrono::steady_clock::now();
    BundleOptions bo;
    bo.refine_focal = final_round && options_.refine_focal;
    bo.refine_distortion = final_round && options_.refine_distortion;
    bo.max_iterations = iterations;
    BundleAdjust(rec_, bo);
    FilterOutliers();
    if (stats_) {
      stats_->bundle_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++stats_->bundle_runs;
    }
  }

  void FilterOutliers() {
    for (Track& t : rec_.tracks) {
      if (!t.triangulated) continue;
      int used = 0;
      std::vector<Eigen::Vector3d> centers;
      for (size_t o = 0; o < t.observations.size(); ++o) {
        if (t.rejected[o] || !rec_.cam_from_world[t.observations[o].frame]) continue;
        if (Error(t, o) > options_.max_reprojection_px) {
          t.rejected[o] = 1;
        } else {
          ++used;
          centers.push_back(CameraCenter(*rec_.cam_from_world[t.observations[o].frame]));
        }
      }
      if (used < 2 || MaxTriangulationAngle(centers, t.xyz) <
                          0.5 * options_.min_triangulation_deg * M_PI / 180) {
        t.triangulated = false;
      }
    }
  }

  void Initialize() {
    // Candidate pairs, most matches first; the one that triangulates most points wins.
    std::vector<int> order(pairs_.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return pairs_[a].matches.size() > pairs_[b].matches.size(); });
    if (order.size() > 30) order.resize(30);
    int best_pair = -1, best_count = 0;
    Pose best_pose;
    for (int pi : order) {
      const PairMatches& p = pairs_[pi];
      // Both frames' points as frame i's camera, without distortion, would see them.
      const CameraIntrinsics& k = rec_.cameras.ForFrame(p.i);
      const CameraIntrinsics& kj = rec_.cameras.ForFrame(p.j);
      const cv::Mat km = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      std::vector<cv::Point2d> a, b;
      for (const auto& [ka, kb] : p.matches) {
        const Eigen::Vector2d ua = k.Undistort(rec_.keypoints[p.i][ka]);
        const Eigen::Vector2d ub = UndistortInto(kj, k, rec_.keypoints[p.j][kb]);
        a.emplace_back(ua.x(), ua.y());
        b.emplace_back(ub.x(), ub.y());
      }
      cv::Mat mask;
      cv::theRNG() = cv::RNG(0x1a170000u + static_cast<std::uint64_t>(pi));  // repeatable
      const cv::Mat e = cv::findEssentialMat(a, b, km, cv::RANSAC, 0.999, 1.0, mask);
      if (e.rows != 3) continue;
      cv::Mat r, t;
      cv::recoverPose(e, a, b, km, r, t, mask);
      Eigen::Matrix3d re;
      Eigen::Vector3d te;
      cv::cv2eigen(r, re);
      cv::cv2eigen(t, te);
      Pose rel = Pose::Identity();
      rel.linear() = re;
      rel.translation() = te.normalized();
      // Count points that triangulate in front of both with a good angle and small error.
      const std::vector<Pose> poses = {Pose::Identity(), rel};
      const std::vector<Eigen::Vector3d> centers = {Eigen::Vector3d::Zero(), CameraCenter(rel)};
      int good = 0;
      for (const auto& [ka, kb] : p.matches) {
        const Eigen::Vector2d xa = Normalised(p.i, ka), xb = Normalised(p.j, kb);
        const Eigen::Vector3d x = TriangulateDlt(poses, {xa, xb});
        const Eigen::Vector3d xc = rel * x;
        if (x.z() <= 0 || xc.z() <= 0) continue;
        if (MaxTriangulationAngle(centers, x) < options_.min_triangulation_deg * M_PI / 180) {
          continue;
        }
        if ((k.Project(x) - rec_.keypoints[p.i][ka]).norm() > options_.max_reprojection_px ||
            (kj.Project(xc) - rec_.keypoints[p.j][kb]).norm() > options_.max_reprojection_px) {
          continue;
        }
        ++good;
      }
      if (good > best_count) {
        best_count = good;
        best_pair = pi;
        best_pose = rel;
      }
    }
    if (best_pair < 0 || best_count < options_.min_init_points) {
      throw InputError(
          "no two frames overlap enough to start the reconstruction (best pair triangulates " +
          std::to_string(best_count) + " points, " + std::to_string(options_.min_init_points) +
          " needed): frames without texture, without overlap or without camera motion?");
    }
    const PairMatches& p = pairs_[best_pair];
    if (stats_) {
      stats_->init_i = p.i;
      stats_->init_j = p.j;
    }
    spdlog::debug("reconstruct: starting pair {}-{} ({} points)", p.i, p.j, best_count);
    rec_.cam_from_world[p.i] = Pose::Identity();
    rec_.cam_from_world[p.j] = best_pose;
    TriangulateFrame(p.j);
    Bundle(false, 50);
  }

  bool RegisterFrame(int frame) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    std::vector<int> track_ids;
    for (int ti : tracks_of_frame_[frame]) {
      const Track& t = rec_.tracks[ti];
      if (!t.triangulated) continue;
      for (const Observation& o : t.observations) {
        if (o.frame != frame) continue;
        const Eigen::Vector2d u =
            rec_.cameras.ForFrame(frame).Undistort(rec_.keypoints[frame][o.keypoint]);
        object.emplace_back(t.xyz.x(), t.xyz.y(), t.xyz.z());
        image.emplace_back(u.x(), u.y());
        track_ids.push_back(ti);
      }
    }
    if (static_cast<int>(object.size()) < options_.min_pnp_inliers) return false;
    const CameraIntrinsics& k = rec_.cameras.ForFrame(frame);
    const cv::Mat km = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    cv::theRNG() = cv::RNG(0x9e990000u + object.size());  // repeatable
    const bool ok = cv::solvePnPRansac(object, image, km, cv::noArray(), rvec, tvec, false, 1000,
                                       static_cast<float>(options_.pnp_ransac_px), 0.9999, inliers,
                                       cv::SOLVEPNP_EPNP);
    if (!ok || static_cast<int>(inliers.size()) < options_.min_pnp_inliers) return false;
    std::vector<cv::Point3d> oi;
    std::vector<cv::Point2d> ii;
    for (int i : inliers) {
      oi.push_back(object[i]);
      ii.push_back(image[i]);
    }
    cv::solvePnPRefineLM(oi, ii, km, cv::noArray(), rvec, tvec);
    cv::Mat r;
    cv::Rodrigues(rvec, r);
    Eigen::Matrix3d re;
    Eigen::Vector3d te;
    cv::cv2eigen(r, re);
    cv::cv2eigen(tvec, te);
    Pose pose = Pose::Identity();
    pose.linear() = re;
    pose.translation() = te;
    rec_.cam_from_world[frame] = pose;
    return true;
  }

  const std::vector<FrameFeatures>& features_;
  const std::vector<PairMatches>& pairs_;
  SfmOptions options_;
  SfmStats* stats_;
  Reconstruction rec_;
  std::vector<std::vector<int>> tracks_of_frame_;
};

}  // namespace

void SfmOptions::Check() const {
  if (min_pnp_inliers < 4) throw InputError("SfM: a frame needs at least 4 PnP inliers");
  if (!(pnp_ransac_px > 0) || !(max_reprojection_px > 0)) {
    throw InputError("SfM: the RANSAC and reprojection thresholds must be > 0 px");
  }
  if (!(min_triangulation_deg >= 0)) throw InputError("SfM: the triangulation angle must be >= 0");
  if (min_init_points < 8) throw InputError("SfM: the starting pair needs at least 8 points");
  if (threads < 1) throw InputError("--threads must be at least 1");
}

Reconstruction IncrementalSfm(const std::vector<FrameFeatures>& features,
                              const std::vector<PairMatches>& pairs, const FrameCameras& cameras,
                              const SfmOptions& options, SfmStats* stats) {
  options.Check();
  if (!cameras.Valid() || cameras.NumFrames() != static_cast<int>(features.size())) {
    throw std::invalid_argument("IncrementalSfm: a camera for every frame");
  }
  Mapper mapper(features, pairs, cameras, options, stats);
  return mapper.Run();
}

}  // namespace jointdq::reconstruct

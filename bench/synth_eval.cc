// synth_eval DIR: checks a `jointdq synth` output against its own ground truth.
//  - mask IoU: gt_mesh.ply's damaged faces projected with each frame's camera (z-buffered) vs
//    masks/NNNN.png;
//  - marker corners: OpenCV aruco (tag36h11, subpixel refinement) vs the projected
//    corners_world, for markers fully inside the picture.
// Prints one summary line per metric; exit status 1 if a target is missed (IoU < 0.95, corner
// error >= 1 px).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/camera_json.h"
#include "io/mesh_io.h"
#include "synth/camera.h"
#include "synth/mask_eval.h"

namespace fs = std::filesystem;
using jointdq::CameraIntrinsics;
using jointdq::IntrinsicsFromJson;
using jointdq::Pose;
using jointdq::PoseFromJson;

namespace {}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: synth_eval DIR\n");
    return 2;
  }
  const fs::path dir = argv[1];
  std::ifstream in(dir / "scene.json");
  const nlohmann::json scene = nlohmann::json::parse(in);
  const CameraIntrinsics k = IntrinsicsFromJson(scene["intrinsics"]);
  bool ok = true;

  if (scene.contains("ground_truth")) {
    const jointdq::ColoredMesh mesh =
        jointdq::ReadMesh(dir / scene["ground_truth"]["mesh"].get<std::string>());
    std::vector<std::uint8_t> face_is_damage(mesh.triangles.size());
    auto red = [&](std::uint32_t v) {
      const auto& c = mesh.colors[v];
      return c.r > 230 && std::max(c.g, c.b) < 25;
    };
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      const auto& t = mesh.triangles[f];
      face_is_damage[f] = red(t[0]) && red(t[1]) && red(t[2]);
    }
    double iou_sum = 0, iou_min = 1;
    int n = 0, with_damage = 0;
    for (const auto& frame : scene["frames"]) {
      const cv::Mat mask =
          cv::imread((dir / frame["mask"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
      std::vector<std::uint8_t> rendered(mask.begin<std::uint8_t>(), mask.end<std::uint8_t>());
      const auto projected = jointdq::synth::ProjectDamageMask(
          mesh, face_is_damage, k, PoseFromJson(frame["cam_from_world"]));
      const double iou = jointdq::synth::MaskIoU(rendered, projected);
      iou_sum += iou;
      iou_min = std::min(iou_min, iou);
      with_damage += cv::countNonZero(mask) > 0;
      ++n;
    }
    const double mean = n ? iou_sum / n : 0;
    std::printf("mask IoU: mean %.4f, min %.4f over %d frames (%d with visible damage)\n", mean,
                iou_min, n, with_damage);
    ok = ok && mean >= 0.95;
  }

  if (!scene["markers"].empty()) {
    const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
    auto params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    int expected = 0, found = 0, corners_n = 0;
    double err_sum = 0, err_max = 0;
    for (const auto& frame : scene["frames"]) {
      const cv::Mat img = cv::imread((dir / frame["image"].get<std::string>()).string());
      std::vector<std::vector<cv::Point2f>> corners;
      std::vector<int> ids;
      cv::aruco::detectMarkers(img, dict, corners, ids, params);
      const Pose pose = PoseFromJson(frame["cam_from_world"]);
      for (const auto& m : scene["markers"]) {
        std::vector<Eigen::Vector2d> proj;
        bool inside = true;
        for (const auto& c : m["corners_world"]) {
          const Eigen::Vector3d pc = pose * Eigen::Vector3d(c[0], c[1], c[2]);
          const Eigen::Vector2d uv = k.Project(pc);
          inside = inside && pc.z() > 0 && uv.x() > 10 && uv.y() > 10 && uv.x() < k.width - 10 &&
                   uv.y() < k.height - 10;
          proj.push_back(uv);
        }
        if (!inside) continue;
        ++expected;
        for (size_t d = 0; d < ids.size(); ++d) {
          if (ids[d] != m["id"].get<int>()) continue;
          ++found;
          for (int c = 0; c < 4; ++c) {
            const double e =
                std::hypot(corners[d][c].x - proj[c].x(), corners[d][c].y - proj[c].y());
            err_sum += e;
            err_max = std::max(err_max, e);
            ++corners_n;
          }
          break;
        }
      }
    }
    std::printf("markers: %d of %d fully visible found; corner error mean %.3f px, max %.3f px\n",
                found, expected, corners_n ? err_sum / corners_n : 0.0, err_max);
    ok = ok && found == expected && err_max < 1.0;
  }
  return ok ? 0 : 1;
}

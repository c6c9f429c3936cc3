#include "reconstruct/colmap_sfm.h"

#include <fmt/core.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace jointdq::reconstruct {
namespace {

void RunStep(const std::string& name, const std::string& args, const ColmapOptions& options,
             const std::filesystem::path& work_dir, std::map<std::string, double>* seconds) {
  const std::filesystem::path log = work_dir / "colmap.log";
  const std::string cmd =
      fmt::format("{} {} {} >> '{}' 2>&1", options.executable, name, args, log.string());
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  if (seconds) {
    (*seconds)["colmap_" + name] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (rc != 0) {
    throw InputError(fmt::format("--sfm colmap: 'colmap {}' failed (status {}); see {}", name, rc,
                                 log.string()));
  }
}

}  // namespace

Reconstruction ReadColmapTextModel(const std::filesystem::path& model_dir,
                                   const std::vector<std::filesystem::path>& frames,
                                   const FrameCameras* cameras) {
  if (cameras && (cameras->NumFrames() != static_cast<int>(frames.size()) || !cameras->Valid())) {
    throw std::invalid_argument("ReadColmapTextModel: a camera for every frame");
  }
  Reconstruction rec;
  rec.cam_from_world.resize(frames.size());
  rec.keypoints.resize(frames.size());
  std::map<std::string, int> frame_of_name;
  for (size_t f = 0; f < frames.size(); ++f) {
    frame_of_name[frames[f].filename().string()] = static_cast<int>(f);
  }
  auto open = [&](const char* name) {
    std::ifstream in(model_dir / name);
    if (!in) throw FileError(model_dir / name, "cannot read the COLMAP model");
    return in;
  };
  std::string line;
  std::map<int, CameraIntrinsics> colmap_cameras;
  int first_camera = -1;
  {
    std::ifstream in = open("cameras.txt");
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      int id = 0;
      std::string model;
      CameraIntrinsics k;
      ss >> id >> model >> k.width >> k.height;
      std::vector<double> p;
      double v = 0;
      while (ss >> v) p.push_back(v);
      if ((model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL") &&
          p.size() >= 3) {
        k.fx = k.fy = p[0];
        k.cx = p[1] - 0.5;
        k.cy = p[2] - 0.5;
        if (p.size() >= 4) k.k1 = p[3];
        if (model == "RADIAL" && p.size() >= 5) k.k2 = p[4];
      } else if ((model == "PINHOLE" || model == "OPENCV") && p.size() >= 4) {
        k.fx = p[0];
        k.fy = p[1];
        k.cx = p[2] - 0.5;
        k.cy = p[3] - 0.5;
        if (model == "OPENCV" && p.size() >= 6) {
          k.k1 = p[4];
          k.k2 = p[5];
        }
      } else {
        throw FileError(model_dir / "cameras.txt", "unsupported COLMAP camera model " + model);
      }
      colmap_cameras[id] = k;
      if (first_camera < 0) first_camera = id;
    }
  }
  if (colmap_cameras.empty()) {
    throw FileError(model_dir / "cameras.txt", "the COLMAP model has no camera");
  }
  rec.cameras =
      cameras ? *cameras
              : FrameCameras::One(colmap_cameras.at(first_camera), static_cast<int>(frames.size()));
  std::vector<char> camera_set(rec.cameras.cameras.size(), cameras ? 0 : 1);
  std::map<int, int> frame_of_image;
  {
    std::ifstream in = open("images.txt");
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      int image_id = 0, camera_id = 0;
      double qw, qx, qy, qz, tx, ty, tz;
      std::string name;
      ss >> image_id >> qw >> qx >> qy >> qz >> tx >> ty >> tz >> camera_id >> name;
      std::string points;
      std::getline(in, points);
      const auto it = frame_of_name.find(std::filesystem::path(name).filename().string());
      if (it == frame_of_name.end()) continue;
      Pose p = Pose::Identity();
      p.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      p.translation() = Eigen::Vector3d(tx, ty, tz);
      rec.cam_from_world[it->second] = p;
      frame_of_image[image_id] = it->second;
      const auto c = static_cast<size_t>(rec.cameras.camera_of_frame.at(it->second));
      if (!camera_set[c] && colmap_cameras.count(camera_id)) {
        rec.cameras.cameras[c] = colmap_cameras.at(camera_id);
        camera_set[c] = 1;
      }
      std::istringstream ps(points);
      double x, y;
      long long pid;
      while (ps >> x >> y >> pid) rec.keypoints[it->second].emplace_back(x - 0.5, y - 0.5);
    }
  }
  {
    std::ifstream in = open("points3D.txt");
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      long long id;
      double x, y, z, err;
      int r, g, b;
      ss >> id >> x >> y >> z >> r >> g >> b >> err;
      Track t;
      t.xyz = Eigen::Vector3d(x, y, z);
      t.color = Rgb8{static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                     static_cast<std::uint8_t>(b)};
      int image_id, idx;
      while (ss >> image_id >> idx) {
        const auto it = frame_of_image.find(image_id);
        if (it == frame_of_image.end() || idx < 0 ||
            idx >= static_cast<int>(rec.keypoints[it->second].size())) {
          continue;
        }
        t.observations.push_back({it->second, idx});
      }
      if (t.observations.size() < 2) continue;
      t.rejected.assign(t.observations.size(), 0);
      t.triangulated = true;
      rec.tracks.push_back(std::move(t));
    }
  }
  return rec;
}

void ColmapOptions::Check() const {
  if (executable.empty()) throw InputError("--sfm colmap: no colmap program named");
  if (overlap < 1) throw InputError("--sfm colmap: the sequential overlap must be at least 1");
  if (max_image_size < 64) throw InputError("--max-image-size must be at least 64 px");
  if (threads < 1) throw InputError("--threads must be at least 1");
}

Reconstruction RunColmapSfm(const std::vector<std::filesystem::path>& frames,
                            const std::optional<CameraIntrinsics>& intrinsics,
                            const std::filesystem::path& work_dir, const ColmapOptions& options,
                            std::map<std::string, double>* seconds, const FrameCameras* cameras) {
  options.Check();
  if (frames.empty()) throw InputError("--sfm colmap: no frames");
  if (std::system((options.executable + " help > /dev/null 2>&1").c_str()) != 0) {
    throw InputError("--sfm colmap: the 'colmap' program was not found (apt install colmap)");
  }
  std::filesystem::remove_all(work_dir);
  std::filesystem::create_directories(work_dir / "sparse");
  std::filesystem::create_directories(work_dir / "text");
  std::string image_path = frames.front().parent_path().string();
  const std::string db = (work_dir / "database.db").string();
  std::string camera = "--ImageReader.single_camera 1";
  if (cameras && cameras->NumCameras() > 1) {
    if (intrinsics) throw InputError("--sfm colmap: given intrinsics describe one camera");
    // One folder per camera, of links to its frames.
    const std::filesystem::path linked = work_dir / "images";
    for (size_t f = 0; f < frames.size(); ++f) {
      const std::filesystem::path dir =
          linked / fmt::format("camera{}", cameras->camera_of_frame.at(f) + 1);
      std::filesystem::create_directories(dir);
      std::filesystem::create_symlink(std::filesystem::absolute(frames[f]),
                                      dir / frames[f].filename());
    }
    image_path = linked.string();
    camera = "--ImageReader.single_camera_per_folder 1";
  }
  std::string mapper_fixed;
  if (intrinsics) {
    const CameraIntrinsics& k = *intrinsics;
    camera += fmt::format(
        " --ImageReader.camera_model OPENCV --ImageReader.camera_params "
        "'{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},0,0'",
        k.fx, k.fy, k.cx + 0.5, k.cy + 0.5, k.k1, k.k2);
    mapper_fixed =
        " --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0"
        " --Mapper.ba_refine_extra_params 0";
  } else {
    camera += " --ImageReader.camera_model RADIAL";
  }
  RunStep("feature_extractor",
          fmt::format("--database_path '{}' --image_path '{}' {} --SiftExtraction.use_gpu 0 "
                      "--SiftExtraction.num_threads {} --SiftExtraction.max_image_size {}",
                      db, image_path, camera, options.threads, options.max_image_size),
          options, work_dir, seconds);
  if (options.exhaustive) {
    RunStep("exhaustive_matcher",
            fmt::format("--database_path '{}' --SiftMatching.use_gpu 0 "
                        "--SiftMatching.num_threads {}",
                        db, options.threads),
            options, work_dir, seconds);
  } else {
    RunStep("sequential_matcher",
            fmt::format("--database_path '{}' --SiftMatching.use_gpu 0 "
                        "--SiftMatching.num_threads {} --SequentialMatching.overlap {}",
                        db, options.threads, options.overlap),
            options, work_dir, seconds);
  }
  RunStep(
      "mapper",
      fmt::format("--database_path '{}' --image_path '{}' --output_path '{}' "
                  "--Mapper.num_threads {}{}",
                  db, image_path, (work_dir / "sparse").string(), options.threads, mapper_fixed),
      options, work_dir, seconds);
  if (!std::filesystem::exists(work_dir / "sparse" / "0")) {
    throw InputError("--sfm colmap: COLMAP reconstructed nothing; see " +
                     (work_dir / "colmap.log").string());
  }
  RunStep("model_converter",
          fmt::format("--input_path '{}' --output_path '{}' --output_type TXT",
                      (work_dir / "sparse" / "0").string(), (work_dir / "text").string()),
          options, work_dir, seconds);
  Reconstruction rec = ReadColmapTextModel(work_dir / "text", frames, cameras);
  if (rec.NumRegistered() < 2) throw InputError("--sfm colmap: fewer than 2 frames registered");
  return rec;
}

}  // namespace jointdq::reconstruct

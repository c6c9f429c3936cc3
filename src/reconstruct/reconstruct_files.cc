// cameras.json and recon.json: ReconstructResult on disk (docs/reconstruct.md).
#include <fmt/core.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/bounded_json.h"
#include "core/camera_json.h"
#include "core/error.h"
#include "reconstruct/reconstruct.h"

namespace jointdq::reconstruct {
namespace {

constexpr const char* kCamerasFile = "cameras.json";
constexpr const char* kReconFile = "recon.json";

nlohmann::json OrientationJson(const FrameOrientation& o) {
  nlohmann::json j = {{"source", o.source.string()},
                      {"stored_size", {o.stored_width, o.stored_height}},
                      {"exif_orientation", o.exif_orientation},
                      {"turned_cw_deg", o.turn.cw_degrees},
                      {"mirrored", o.turn.mirrored},
                      {"rewritten", o.rewritten}};
  if (o.video_rotation_deg != 0) j["video_rotation_deg"] = o.video_rotation_deg;
  return j;
}

FrameOrientation OrientationFromJson(const nlohmann::json& j) {
  FrameOrientation o;
  o.source = j.at("source").get<std::string>();
  o.stored_width = JsonInteger(j.at("stored_size").at(0));
  o.stored_height = JsonInteger(j.at("stored_size").at(1));
  o.exif_orientation = JsonInteger(j.at("exif_orientation"));
  o.turn.cw_degrees = JsonInteger(j.at("turned_cw_deg"));
  if (o.turn.cw_degrees % 90 != 0 || o.turn.cw_degrees < 0 || o.turn.cw_degrees >= 360) {
    throw std::runtime_error("turned_cw_deg is not 0, 90, 180 or 270");
  }
  o.turn.mirrored = j.at("mirrored").get<bool>();
  o.rewritten = j.at("rewritten").get<bool>();
  o.video_rotation_deg =
      j.contains("video_rotation_deg") ? JsonInteger(j["video_rotation_deg"]) : 0;
  return o;
}

nlohmann::json CamerasListJson(const FrameCameras& cameras) {
  nlohmann::json list = nlohmann::json::array();
  for (const CameraIntrinsics& k : cameras.cameras)
    list.push_back(nlohmann::json(IntrinsicsToJson(k)));
  return list;
}

// The cameras of recon.json: its "cameras" list, or (one camera) its "intrinsics".
std::vector<CameraIntrinsics> CamerasFromJson(const nlohmann::json& j) {
  std::vector<CameraIntrinsics> cameras;
  if (j.contains("cameras")) {
    for (const nlohmann::json& k : j.at("cameras")) cameras.push_back(IntrinsicsFromJson(k));
  } else {
    cameras.push_back(IntrinsicsFromJson(j.at("intrinsics")));
  }
  if (cameras.empty()) throw std::runtime_error("no camera");
  return cameras;
}

nlohmann::json CamerasJson(const ReconstructResult& r) {
  nlohmann::json cams;
  cams["format"] = "jointdq-cameras";
  cams["version"] = 1;
  cams["units"] = r.Metric() ? "mm" : "arbitrary";
  // "intrinsics": the first camera, for readers of one camera (--intrinsics cameras.json).
  cams["intrinsics"] = IntrinsicsToJson(r.FirstCamera());
  cams["cameras"] = CamerasListJson(r.cameras);
  cams["frames"] = nlohmann::json::array();
  for (size_t f = 0; f < r.frames.size() && f < r.cam_from_world.size(); ++f) {
    if (!r.cam_from_world[f]) continue;
    nlohmann::json frame = {{"image", r.frames[f].string()},
                            {"camera", r.cameras.camera_of_frame.at(f)},
                            {"cam_from_world", PoseToJson(*r.cam_from_world[f])}};
    if (f < r.orientation.size()) frame["orientation"] = OrientationJson(r.orientation[f]);
    cams["frames"].push_back(std::move(frame));
  }
  return cams;
}

nlohmann::json DenseJson(const DenseSummary& d, const ReconstructResult& r) {
  return {{"mesh", r.mesh_faces > 0 ? "mesh.ply" : ""},
          {"vertices", r.mesh_vertices},
          {"faces", r.mesh_faces},
          {"cell", d.cell},
          {"grid", {d.grid_width, d.grid_height}},
          {"origin_xy", {d.x0, d.y0}},
          {"z_range", {d.z_min, d.z_max}},
          {"z_step", d.z_step},
          {"ncc_window", d.window},
          {"groove_ncc_window", d.groove_window},
          {"valid_cells", d.valid_cells},
          {"filled_cells", d.filled_cells},
          {"sweep_views", d.sweep_views},
          {"color_views", d.color_views},
          {"colors", d.colors},
          {"damage", d.damage}};
}

DenseSummary DenseFromJson(const nlohmann::json& j) {
  DenseSummary d;
  d.cell = j.at("cell").get<double>();
  d.grid_width = JsonInteger(j.at("grid").at(0));
  d.grid_height = JsonInteger(j.at("grid").at(1));
  d.x0 = j.at("origin_xy").at(0).get<double>();
  d.y0 = j.at("origin_xy").at(1).get<double>();
  d.z_min = j.at("z_range").at(0).get<double>();
  d.z_max = j.at("z_range").at(1).get<double>();
  d.z_step = j.at("z_step").get<double>();
  d.window = JsonInteger(j.at("ncc_window"));
  d.groove_window = JsonInteger(j.at("groove_ncc_window"));
  d.valid_cells = JsonInteger(j.at("valid_cells"));
  d.filled_cells = JsonInteger(j.at("filled_cells"));
  d.sweep_views = JsonInteger(j.at("sweep_views"));
  d.color_views = JsonInteger(j.at("color_views"));
  d.colors = j.at("colors").get<std::string>();
  d.damage = j.at("damage").get<std::string>();
  return d;
}

nlohmann::json ReconJson(const ReconstructResult& r) {
  nlohmann::json j;
  j["format"] = "jointdq-recon";
  j["version"] = 1;
  j["input"] = r.input.string();
  j["sfm"] = SfmBackendName(r.sfm_backend);
  j["units"] = r.Metric() ? "mm" : "arbitrary";
  j["frames_in"] = r.frames_in;
  j["frames_registered"] = r.frames_registered;
  j["points"] = r.points;
  j["observations"] = r.observations;
  j["mean_reprojection_error_px"] = r.mean_reprojection_px;
  j["intrinsics"] = IntrinsicsToJson(r.FirstCamera());
  j["cameras"] = CamerasListJson(r.cameras);
  j["intrinsics_source"] = r.intrinsics_source;
  j["scale"] = {{"source", r.scale_source},
                {"mm_per_model_unit", r.mm_per_unit},
                {"relative_uncertainty", r.scale_relative_uncertainty}};
  nlohmann::json markers = nlohmann::json::array();
  for (const ReconstructedMarker& m : r.markers) {
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& c : m.corners_world) corners.push_back({c.x(), c.y(), c.z()});
    markers.push_back({{"id", m.id}, {"views", m.views}, {"corners_world", corners}});
  }
  j["markers"] = std::move(markers);
  j["alignment"] = {{"plane_inliers", r.plane_inliers},
                    {"plane_rms", r.plane_rms},
                    {"joint_direction", r.joint_direction},
                    {"groove_width_mm", r.groove_width_mm}};
  if (r.dense) j["dense"] = DenseJson(*r.dense, r);
  j["camera_height"] = {{"median", r.camera_height_median},
                        {"min", r.camera_height_min},
                        {"max", r.camera_height_max}};
  j["starting_pair"] = {r.starting_pair_i, r.starting_pair_j};
  j["bundle_adjustments"] = r.bundle_adjustments;
  j["seconds"] = r.seconds;
  j["warnings"] = r.warnings;
  return j;
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path, const char* format) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot be read (was the reconstruction finished?)");
  BoundedJson parsed = ParseBoundedJson(in);
  if (!parsed.ok()) throw FileError(path, "is not valid JSON (" + parsed.error + ")");
  nlohmann::json j = std::move(parsed.value);
  if (!j.is_object()) throw FileError(path, "is not a JSON object");
  if (JsonStringOr(j, "format", "") != format || !(j.contains("version") && j["version"] == 1)) {
    throw FileError(path, std::string("is not a version 1 ") + format + " file");
  }
  return j;
}

void FillFromRecon(const nlohmann::json& j, ReconstructResult& r) {
  r.input = j.at("input").get<std::string>();
  r.sfm_backend = ParseSfmBackend(j.at("sfm").get<std::string>());
  r.frames_in = JsonInteger(j.at("frames_in"));
  r.frames_registered = JsonInteger(j.at("frames_registered"));
  r.points = JsonInteger(j.at("points"));
  r.observations = JsonInteger(j.at("observations"));
  r.mean_reprojection_px = j.at("mean_reprojection_error_px").get<double>();
  r.cameras.cameras = CamerasFromJson(j);
  r.intrinsics_source = j.at("intrinsics_source").get<std::string>();
  const nlohmann::json& scale = j.at("scale");
  r.scale_source = scale.at("source").get<std::string>();
  r.mm_per_unit = scale.at("mm_per_model_unit").get<double>();
  r.scale_relative_uncertainty = scale.at("relative_uncertainty").get<double>();
  for (const nlohmann::json& m : j.at("markers")) {
    ReconstructedMarker marker;
    marker.id = JsonInteger(m.at("id"));
    marker.views = JsonInteger(m.at("views"));
    const nlohmann::json& corners = m.at("corners_world");
    if (corners.size() != 4) throw std::runtime_error("a marker without 4 corners");
    for (int c = 0; c < 4; ++c) {
      marker.corners_world[c] =
          Eigen::Vector3d(corners[c].at(0).get<double>(), corners[c].at(1).get<double>(),
                          corners[c].at(2).get<double>());
    }
    r.markers.push_back(marker);
  }
  const nlohmann::json& align = j.at("alignment");
  r.plane_inliers = JsonInteger(align.at("plane_inliers"));
  r.plane_rms = align.at("plane_rms").get<double>();
  r.joint_direction = align.at("joint_direction").get<std::string>();
  r.groove_width_mm = align.at("groove_width_mm").get<double>();
  if (j.contains("dense")) {
    r.dense = DenseFromJson(j["dense"]);
    r.mesh_vertices = JsonInteger(j["dense"].at("vertices"));
    r.mesh_faces = JsonInteger(j["dense"].at("faces"));
  }
  const nlohmann::json& height = j.at("camera_height");
  r.camera_height_median = height.at("median").get<double>();
  r.camera_height_min = height.at("min").get<double>();
  r.camera_height_max = height.at("max").get<double>();
  r.starting_pair_i = JsonInteger(j.at("starting_pair").at(0));
  r.starting_pair_j = JsonInteger(j.at("starting_pair").at(1));
  r.bundle_adjustments = JsonInteger(j.at("bundle_adjustments"));
  r.warnings = j.at("warnings").get<std::vector<std::string>>();
  r.seconds = j.at("seconds").get<std::map<std::string, double>>();
}

}  // namespace

const char* SfmBackendName(SfmBackend backend) {
  return backend == SfmBackend::kColmap ? "colmap" : "builtin";
}

std::map<std::string, SfmBackend> SfmBackendsByName() {
  return {{SfmBackendName(SfmBackend::kBuiltin), SfmBackend::kBuiltin},
          {SfmBackendName(SfmBackend::kColmap), SfmBackend::kColmap}};
}

SfmBackend ParseSfmBackend(const std::string& name) {
  const auto backends = SfmBackendsByName();
  if (const auto it = backends.find(name); it != backends.end()) return it->second;
  throw InputError("--sfm " + name + ": expected builtin or colmap");
}

void WriteReconstructResult(const std::filesystem::path& dir, const ReconstructResult& result) {
  WriteTextFileAtomically(dir / kCamerasFile, CamerasJson(result).dump(2) + "\n");
  WriteTextFileAtomically(dir / kReconFile, ReconJson(result).dump(2) + "\n");
}

ReconstructResult ReadReconstructResult(const std::filesystem::path& dir) {
  ReconstructResult r;
  const std::filesystem::path recon_path = dir / kReconFile;
  const std::filesystem::path cams_path = dir / kCamerasFile;
  const nlohmann::json recon = ReadJsonFile(recon_path, "jointdq-recon");
  const nlohmann::json cams = ReadJsonFile(cams_path, "jointdq-cameras");
  try {
    FillFromRecon(recon, r);
  } catch (const std::exception& e) {
    throw FileError(recon_path, std::string("is incomplete: ") + e.what());
  }
  try {
    for (const nlohmann::json& f : cams.at("frames")) {
      r.frames.emplace_back(f.at("image").get<std::string>());
      const int camera = f.contains("camera") ? JsonInteger(f["camera"]) : 0;
      if (camera < 0 || camera >= r.cameras.NumCameras()) {
        throw std::runtime_error(fmt::format("frame {} names camera {}, there are {}",
                                             f.at("image").get<std::string>(), camera,
                                             r.cameras.NumCameras()));
      }
      r.cameras.camera_of_frame.push_back(camera);
      r.cam_from_world.emplace_back(PoseFromJson(f.at("cam_from_world")));
      if (f.contains("orientation")) r.orientation.push_back(OrientationFromJson(f["orientation"]));
    }
    if (!r.orientation.empty() && r.orientation.size() != r.frames.size()) {
      throw std::runtime_error("some frames have an orientation record and some none");
    }
  } catch (const std::exception& e) {
    throw FileError(cams_path, std::string("is incomplete: ") + e.what());
  }
  return r;
}

}  // namespace jointdq::reconstruct

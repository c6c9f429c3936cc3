// cameras.json and recon.json carry ReconstructResult exactly: what a later stage reads back is
// what the stage returned.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/error.h"
#include "reconstruct/reconstruct.h"

namespace fs = std::filesystem;

namespace jointdq::reconstruct {
namespace {

ReconstructResult Sample() {
  ReconstructResult r;
  r.input = "/videos/joint 7.mp4";
  r.sfm_backend = SfmBackend::kColmap;
  r.frames_in = 3;
  r.frames_registered = 2;
  r.points = 1234;
  r.observations = 5678;
  r.mean_reprojection_px = 0.4123456789012345;
  r.cameras.cameras = {{1920, 1080, 1543.25, 1543.5, 959.5, 539.5, -0.0123, 0.00456},
                       {4032, 3024, 3200.5, 3200.5, 2015.5, 1511.5, 0.01, -0.002}};
  r.intrinsics_source = "exif: FocalLengthIn35mmFilm";
  r.scale_source = "markers";
  r.mm_per_unit = 123.45678901234567;
  r.scale_relative_uncertainty = 0.0031;
  ReconstructedMarker m;
  m.id = 3;
  m.views = 17;
  m.corners_world = {Eigen::Vector3d(1.0 / 3, 2, 0.1), Eigen::Vector3d(41, 2.5, -0.2),
                     Eigen::Vector3d(41, 42, 0), Eigen::Vector3d(1e-9, 42, 1e3)};
  r.markers = {m};
  r.plane_inliers = 900;
  r.plane_rms = 0.21;
  r.joint_direction = "sawcut groove in the dense surface";
  r.groove_width_mm = 4.86;
  DenseSummary d;
  d.cell = 0.75;
  d.grid_width = 400;
  d.grid_height = 300;
  d.x0 = -150.25;
  d.y0 = -112.5;
  d.z_min = -60;
  d.z_max = 5;
  d.z_step = 0.25;
  d.window = 7;
  d.groove_window = 5;
  d.valid_cells = 100000;
  d.filled_cells = 321;
  d.sweep_views = 12;
  d.color_views = 50;
  d.colors = "colour-masked frames";
  d.damage = "probability maps";
  r.dense = d;
  r.mesh_vertices = 100000;
  r.mesh_faces = 198000;
  r.camera_height_median = 403.5;
  r.camera_height_min = 380.25;
  r.camera_height_max = 431;
  r.frames = {"frames/0000.png", "frames/0001.png", "frames/0002.png"};
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(-12.5, 3.25, 401.125);
  r.cam_from_world = {p, std::nullopt, Pose::Identity()};
  r.cameras.camera_of_frame = {0, 0, 1};
  r.starting_pair_i = 0;
  r.starting_pair_j = 2;
  r.bundle_adjustments = 4;
  r.warnings = {"1 of 3 frames registered"};
  r.seconds = {{"sfm", 1.5}, {"total", 9.25}};
  return r;
}

class ReconstructFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / "reconstruct_files";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ReconstructFiles, WhatIsWrittenIsReadBackExactly) {
  const ReconstructResult r = Sample();
  WriteReconstructResult(dir_, r);
  const ReconstructResult b = ReadReconstructResult(dir_);
  EXPECT_EQ(b.input, r.input);
  EXPECT_EQ(b.sfm_backend, SfmBackend::kColmap);
  EXPECT_EQ(b.frames_in, 3);
  EXPECT_EQ(b.frames_registered, 2);
  EXPECT_EQ(b.points, r.points);
  EXPECT_EQ(b.observations, r.observations);
  EXPECT_EQ(b.mean_reprojection_px, r.mean_reprojection_px);
  ASSERT_EQ(b.cameras.NumCameras(), 2);
  EXPECT_EQ(b.FirstCamera().fx, r.FirstCamera().fx);
  EXPECT_EQ(b.FirstCamera().k2, r.FirstCamera().k2);
  EXPECT_EQ(b.FirstCamera().width, 1920);
  EXPECT_EQ(b.cameras.cameras[1].fx, 3200.5);
  EXPECT_EQ(b.cameras.cameras[1].height, 3024);
  EXPECT_EQ(b.intrinsics_source, r.intrinsics_source);
  EXPECT_EQ(b.scale_source, "markers");
  EXPECT_EQ(b.mm_per_unit, r.mm_per_unit);  // bit for bit
  EXPECT_EQ(b.scale_relative_uncertainty, r.scale_relative_uncertainty);
  ASSERT_EQ(b.markers.size(), 1u);
  EXPECT_EQ(b.markers[0].id, 3);
  EXPECT_EQ(b.markers[0].views, 17);
  for (int c = 0; c < 4; ++c)
    EXPECT_EQ(b.markers[0].corners_world[c], r.markers[0].corners_world[c]);
  EXPECT_EQ(b.plane_inliers, 900);
  EXPECT_EQ(b.plane_rms, r.plane_rms);
  EXPECT_EQ(b.joint_direction, r.joint_direction);
  EXPECT_EQ(b.groove_width_mm, r.groove_width_mm);
  ASSERT_TRUE(b.dense);
  EXPECT_EQ(b.dense->cell, 0.75);
  EXPECT_EQ(b.dense->grid_width, 400);
  EXPECT_EQ(b.dense->y0, -112.5);
  EXPECT_EQ(b.dense->groove_window, 5);
  EXPECT_EQ(b.dense->colors, "colour-masked frames");
  EXPECT_EQ(b.dense->damage, "probability maps");
  EXPECT_EQ(b.mesh_vertices, 100000);
  EXPECT_EQ(b.mesh_faces, 198000);
  EXPECT_EQ(b.camera_height_median, 403.5);
  EXPECT_EQ(b.camera_height_max, 431);
  // cameras.json lists the registered frames only.
  ASSERT_EQ(b.frames.size(), 2u);
  EXPECT_EQ(b.frames[0], r.frames[0]);
  EXPECT_EQ(b.frames[1], r.frames[2]);
  ASSERT_TRUE(b.cam_from_world[0] && b.cam_from_world[1]);
  EXPECT_EQ(b.cam_from_world[0]->matrix(), r.cam_from_world[0]->matrix());
  EXPECT_EQ(b.cameras.camera_of_frame, (std::vector<int>{0, 1}));
  EXPECT_EQ(b.starting_pair_i, 0);
  EXPECT_EQ(b.starting_pair_j, 2);
  EXPECT_EQ(b.bundle_adjustments, 4);
  EXPECT_EQ(b.warnings, r.warnings);
  EXPECT_EQ(b.seconds, r.seconds);
}

// Files written before a reconstruction could have several cameras name none: one camera, the
// "intrinsics", took every frame. A frame naming a camera that is not listed is refused.
TEST_F(ReconstructFiles, FilesWithoutACameraListHaveOneCamera) {
  ReconstructResult r = Sample();
  WriteReconstructResult(dir_, r);
  for (const char* name : {"recon.json", "cameras.json"}) {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(dir_ / name));
    j.erase("cameras");
    for (auto& f : j["frames"]) f.erase("camera");
    std::ofstream(dir_ / name) << j.dump(2);
  }
  const ReconstructResult b = ReadReconstructResult(dir_);
  ASSERT_EQ(b.cameras.NumCameras(), 1);
  EXPECT_EQ(b.FirstCamera().fx, r.FirstCamera().fx);
  EXPECT_EQ(b.cameras.camera_of_frame, (std::vector<int>{0, 0}));

  nlohmann::json cams = nlohmann::json::parse(std::ifstream(dir_ / "cameras.json"));
  cams["frames"][1]["camera"] = 1;
  std::ofstream(dir_ / "cameras.json") << cams.dump(2);
  try {
    (void)ReadReconstructResult(dir_);
    FAIL() << "a frame of an unlisted camera was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("names camera 1, there are 1"), std::string::npos)
        << e.what();
  }
}

TEST_F(ReconstructFiles, WithoutADenseSurfaceThereIsNoneToReadBack) {
  ReconstructResult r = Sample();
  r.dense.reset();
  r.mesh_vertices = r.mesh_faces = 0;
  r.mm_per_unit = 0;
  WriteReconstructResult(dir_, r);
  const ReconstructResult b = ReadReconstructResult(dir_);
  EXPECT_FALSE(b.dense);
  EXPECT_EQ(b.mesh_faces, 0);
  EXPECT_FALSE(b.Metric());
}

TEST_F(ReconstructFiles, MissingForeignOrIncompleteFilesNameTheFile) {
  EXPECT_THROW((void)ReadReconstructResult(dir_), InputError);
  WriteReconstructResult(dir_, Sample());
  std::ofstream(dir_ / "cameras.json") << R"({"format": "something-else", "version": 1})";
  try {
    (void)ReadReconstructResult(dir_);
    FAIL() << "a foreign cameras.json was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.json"), std::string::npos) << e.what();
  }
  WriteReconstructResult(dir_, Sample());
  std::ofstream(dir_ / "recon.json") << R"({"format": "jointdq-recon", "version": 1})";
  try {
    (void)ReadReconstructResult(dir_);
    FAIL() << "an incomplete recon.json was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("recon.json"), std::string::npos) << e.what();
  }
}

TEST(SfmBackendNames, RoundTripAndAnUnknownOneNamesTheFlag) {
  EXPECT_EQ(ParseSfmBackend(SfmBackendName(SfmBackend::kBuiltin)), SfmBackend::kBuiltin);
  EXPECT_EQ(ParseSfmBackend(SfmBackendName(SfmBackend::kColmap)), SfmBackend::kColmap);
  try {
    (void)ParseSfmBackend("openmvg");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--sfm"), std::string::npos);
  }
}

}  // namespace
}  // namespace jointdq::reconstruct

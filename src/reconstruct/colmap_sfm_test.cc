// Import of COLMAP text models: poses, intrinsics and keypoints in OpenCV's pixel convention.
#include "reconstruct/colmap_sfm.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"

namespace jointdq::reconstruct {
namespace {

namespace fs = std::filesystem;

TEST(ColmapModel, ReadsTextModelIntoOpenCvConventions) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_colmap_model_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "cameras.txt")
      << "# comment\n1 OPENCV 960 540 750 751 480 270 -0.1 0.02 0 0\n";
  // Image 7 = frame b.png, rotated 90 deg about z (qw = qz = sqrt(1/2)); image 9 = a.png.
  std::ofstream(dir / "images.txt") << "# Image list\n"
                                    << "7 0.70710678118 0 0 0.70710678118 1 2 3 1 b.png\n"
                                    << "100.5 200.5 5 300.5 400.5 -1\n"
                                    << "9 1 0 0 0 0 0 0 1 a.png\n"
                                    << "10.5 20.5 5\n";
  std::ofstream(dir / "points3D.txt") << "# points\n5 1 2 3 255 0 10 0.3 7 0 9 0\n";
  const Reconstruction rec = ReadColmapTextModel(dir, {"/x/a.png", "/x/b.png", "/x/c.png"});
  EXPECT_DOUBLE_EQ(rec.cameras.cameras.at(0).fx, 750);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras.at(0).fy, 751);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras.at(0).cx, 479.5);  // COLMAP's pixel centres are at +0.5
  EXPECT_DOUBLE_EQ(rec.cameras.cameras.at(0).k1, -0.1);
  EXPECT_EQ(rec.NumRegistered(), 2);
  EXPECT_FALSE(rec.cam_from_world[2].has_value());
  const Pose& b = *rec.cam_from_world[1];
  EXPECT_NEAR(b.linear()(1, 0), 1.0, 1e-9);  // x axis to y: 90 deg about z
  EXPECT_NEAR(b.translation().z(), 3.0, 1e-12);
  ASSERT_EQ(rec.keypoints[1].size(), 2u);
  EXPECT_DOUBLE_EQ(rec.keypoints[1][0].x(), 100.0);
  ASSERT_EQ(rec.tracks.size(), 1u);
  EXPECT_EQ(rec.tracks[0].observations.size(), 2u);
  EXPECT_EQ(rec.tracks[0].color.r, 255);
  EXPECT_EQ(rec.tracks[0].observations[0].frame, 1);

  fs::remove(dir / "points3D.txt");
  EXPECT_THROW((void)ReadColmapTextModel(dir, {"/x/a.png"}), InputError);
}

// Frames of two cameras: each takes the COLMAP camera of its registered frames; a camera with
// no registered frame keeps the intrinsics it started from.
TEST(ColmapModel, EachCameraTakesTheColmapCameraOfItsFrames) {
  const fs::path dir = fs::temp_directory_path() / "jointdq_colmap_model_cameras_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "cameras.txt") << "1 RADIAL 960 540 750 480 270 -0.1 0.02\n"
                                     << "2 RADIAL 1280 720 1100 640 360 0.01 0\n";
  std::ofstream(dir / "images.txt") << "7 1 0 0 0 1 2 3 2 camera2/b.png\n\n"
                                    << "9 1 0 0 0 0 0 0 1 camera1/a.png\n\n";
  std::ofstream(dir / "points3D.txt") << "";
  FrameCameras start;
  start.cameras = {CameraIntrinsics{960, 540, 700, 700, 479.5, 269.5, 0, 0},
                   CameraIntrinsics{1280, 720, 1000, 1000, 639.5, 359.5, 0, 0},
                   CameraIntrinsics{640, 480, 500, 500, 319.5, 239.5, 0, 0}};
  start.camera_of_frame = {0, 1, 2};
  const Reconstruction rec = ReadColmapTextModel(dir, {"/x/a.png", "/x/b.png", "/x/c.png"}, &start);
  ASSERT_EQ(rec.cameras.NumCameras(), 3);
  EXPECT_EQ(rec.cameras.camera_of_frame, start.camera_of_frame);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras[0].fx, 750);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras[1].fx, 1100);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras[1].cx, 639.5);
  EXPECT_DOUBLE_EQ(rec.cameras.cameras[2].fx, 500);  // not registered: as it started
  EXPECT_EQ(rec.NumRegistered(), 2);
}

TEST(ColmapModel, MissingColmapProgramIsAnInputError) {
  ColmapOptions o;
  o.executable = "/nonexistent/colmap";
  EXPECT_THROW((void)RunColmapSfm({"/x/a.png", "/x/b.png"}, std::nullopt,
                                  fs::temp_directory_path() / "jointdq_colmap_missing", o, nullptr),
               InputError);
}

}  // namespace
}  // namespace jointdq::reconstruct

#include "pipeline/joint_window.h"

#include <gtest/gtest.h>

#include <cmath>

#include "reconstruct/reconstruct.h"

namespace jointdq::pipeline {
namespace {

reconstruct::ReconstructedMarker Marker(double cx, double cy, double half) {
  reconstruct::ReconstructedMarker m;
  m.id = 1;
  m.corners_world = {
      Eigen::Vector3d(cx - half, cy - half, 0), Eigen::Vector3d(cx + half, cy - half, 0),
      Eigen::Vector3d(cx + half, cy + half, 0), Eigen::Vector3d(cx - half, cy + half, 0)};
  return m;
}

// cam_from_world of a camera at (x, y, z) looking straight down (R = diag(1, -1, -1)).
Pose DownCamera(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  p.translation() = Eigen::Vector3d(-x, y, z);
  return p;
}

TEST(JointWindow, CentredOnTheMarkers) {
  reconstruct::ReconstructResult recon;
  recon.markers = {Marker(100, 60, 20), Marker(300, -60, 15)};
  recon.cam_from_world = {DownCamera(-400, 0, 400), DownCamera(900, 0, 400)};
  const JointWindow w = ChooseJointWindow(recon, 500);
  EXPECT_EQ(w.source, "markers");
  EXPECT_DOUBLE_EQ(w.x_from_mm, 200 - 250);
  EXPECT_DOUBLE_EQ(w.x_to_mm, 200 + 250);
}

TEST(JointWindow, WithoutMarkersCentredOnTheCameraPath) {
  reconstruct::ReconstructResult recon;
  recon.cam_from_world = {DownCamera(-100, 30, 400), DownCamera(500, -20, 420),
                          DownCamera(200, 0, 380), std::nullopt};
  const JointWindow w = ChooseJointWindow(recon, 300);
  EXPECT_EQ(w.source, "camera path");
  EXPECT_NEAR(w.x_from_mm, 200 - 150, 1e-9);
  EXPECT_NEAR(w.x_to_mm, 200 + 150, 1e-9);
}

TEST(JointWindow, NeitherMarkersNorCamerasMeasuresTheWholeMesh) {
  const JointWindow w = ChooseJointWindow(reconstruct::ReconstructResult{}, 500);
  EXPECT_EQ(w.source, "whole mesh");
  EXPECT_TRUE(std::isinf(w.x_from_mm) && w.x_from_mm < 0);
  EXPECT_TRUE(std::isinf(w.x_to_mm) && w.x_to_mm > 0);
}

}  // namespace
}  // namespace jointdq::pipeline

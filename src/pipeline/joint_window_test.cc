#include "pipeline/joint_window.h"

#include <gtest/gtest.h>

#include <cmath>

namespace jointdq::pipeline {
namespace {

nlohmann::json Marker(double cx, double cy, double half) {
  return {{"id", 1},
          {"corners_world",
           {{cx - half, cy - half, 0},
            {cx + half, cy - half, 0},
            {cx + half, cy + half, 0},
            {cx - half, cy + half, 0}}}};
}

// cam_from_world of a camera at `centre` looking straight down (R = diag(1, -1, -1)).
nlohmann::json DownCamera(double x, double y, double z) {
  return {{"cam_from_world", {{1, 0, 0, -x}, {0, -1, 0, y}, {0, 0, -1, z}, {0, 0, 0, 1}}}};
}

TEST(JointWindow, CentredOnTheMarkers) {
  nlohmann::json recon = {{"markers", {Marker(100, 60, 20), Marker(300, -60, 15)}}};
  const nlohmann::json cameras = {{"frames", {DownCamera(-400, 0, 400), DownCamera(900, 0, 400)}}};
  const JointWindow w = ChooseJointWindow(recon, cameras, 500);
  EXPECT_EQ(w.source, "markers");
  EXPECT_DOUBLE_EQ(w.x_from_mm, 200 - 250);
  EXPECT_DOUBLE_EQ(w.x_to_mm, 200 + 250);
}

TEST(JointWindow, WithoutMarkersCentredOnTheCameraPath) {
  const nlohmann::json recon = {{"markers", nlohmann::json::array()}};
  nlohmann::json cameras = {{"frames",
                             {DownCamera(-100, 30, 400),
                              DownCamera(500, -20, 420),
                              DownCamera(200, 0, 380),
                              {{"image", "unregistered.png"}}}}};
  const JointWindow w = ChooseJointWindow(recon, cameras, 300);
  EXPECT_EQ(w.source, "camera path");
  EXPECT_NEAR(w.x_from_mm, 200 - 150, 1e-9);
  EXPECT_NEAR(w.x_to_mm, 200 + 150, 1e-9);
}

TEST(JointWindow, NeitherMarkersNorCamerasMeasuresTheWholeMesh) {
  const JointWindow w = ChooseJointWindow(nlohmann::json::object(), nlohmann::json::object(), 500);
  EXPECT_EQ(w.source, "whole mesh");
  EXPECT_TRUE(std::isinf(w.x_from_mm) && w.x_from_mm < 0);
  EXPECT_TRUE(std::isinf(w.x_to_mm) && w.x_to_mm > 0);
}

}  // namespace
}  // namespace jointdq::pipeline

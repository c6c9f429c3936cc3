// The camera model shared by the renderer and the reconstruction.
#include "core/camera.h"

#include <gtest/gtest.h>

namespace jointdq {
namespace {

TEST(CameraModel, UnprojectInvertsProjectWithDistortion) {
  CameraIntrinsics k{1920, 1080, 1500, 1500, 959.5, 539.5, -0.1, 0.03};
  for (double x = -0.5; x <= 0.5; x += 0.1) {
    for (double y = -0.3; y <= 0.3; y += 0.1) {
      const Eigen::Vector2d uv = k.Project(Eigen::Vector3d(x, y, 1));
      EXPECT_LT((k.Unproject(uv) - Eigen::Vector2d(x, y)).norm(), 1e-9);
    }
  }
}

TEST(CameraModel, ScaledKeepsPixelCentres) {
  const CameraIntrinsics k{1920, 1080, 1500, 1500, 959.5, 539.5, 0, 0};
  const CameraIntrinsics h = k.Scaled(0.5);
  EXPECT_EQ(h.width, 960);
  EXPECT_DOUBLE_EQ(h.cx, 479.5);  // the centre stays the centre
  const Eigen::Vector3d p(0.1, -0.2, 1.0);
  const Eigen::Vector2d a = k.Project(p), b = h.Project(p);
  EXPECT_NEAR((a.x() + 0.5) * 0.5 - 0.5, b.x(), 1e-12);
  EXPECT_NEAR((a.y() + 0.5) * 0.5 - 0.5, b.y(), 1e-12);
}

TEST(CameraModel, UnprojectInvertsProjectAtTheCorners) {
  CameraIntrinsics k{640, 360, 500, 500, 319.5, 179.5, 0, 0};
  k.k1 = -0.1;
  k.k2 = 0.03;
  for (double u : {0.0, 100.0, 320.0, 639.0}) {
    for (double v : {0.0, 180.0, 359.0}) {
      const Eigen::Vector2d xy = k.Unproject({u, v});
      const Eigen::Vector2d uv = k.Project(Eigen::Vector3d(xy.x(), xy.y(), 1.0));
      EXPECT_NEAR(uv.x(), u, 1e-6);
      EXPECT_NEAR(uv.y(), v, 1e-6);
    }
  }
}

TEST(CameraModel, CameraCenterIsTheInversePosesTranslation) {
  Pose cam_from_world = Pose::Identity();
  cam_from_world.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cam_from_world.translation() = Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d c = CameraCenter(cam_from_world);
  EXPECT_LT((cam_from_world * c).norm(), 1e-12);
  EXPECT_FALSE(CameraIntrinsics{}.Valid());
  EXPECT_TRUE((CameraIntrinsics{64, 48, 50, 50, 31.5, 23.5, 0, 0}.Valid()));
}

}  // namespace
}  // namespace jointdq

#include "cdpr/model/pose.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace cdpr {
namespace {

TEST(Pose, RollPitchYawIsRzRyRxAboutFixedAxes) {
  const double a = 0.1, b = -0.2, g = 0.3;
  const Mat3 rx = Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix();
  const Mat3 ry = Eigen::AngleAxisd(b, Vec3::UnitY()).toRotationMatrix();
  const Mat3 rz = Eigen::AngleAxisd(g, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(rotation_from_rpy(a, b, g).isApprox(rz * ry * rx, 1e-14));
}

TEST(Pose, RollPitchYawRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), pitch(-1.5, 1.5);
  for (int k = 0; k < 200; ++k) {
    const Vec3 rpy(angle(rng), pitch(rng), angle(rng));
    const Mat3 r = rotation_from_rpy(rpy);
    EXPECT_TRUE(rotation_from_rpy(rpy_from_rotation(r)).isApprox(r, 1e-12));
    EXPECT_NEAR((rpy_from_rotation(r) - rpy).norm(), 0.0, 1e-10);
  }
}

TEST(Pose, ExpIsTheRotationAboutTheVectorAndLogInvertsIt) {
  const Vec3 phi(0.3, -0.4, 1.2);
  const Mat3 expected = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
  EXPECT_TRUE(rotation_exp(phi).isApprox(expected, 1e-14));
  EXPECT_TRUE(rotation_log(rotation_exp(phi)).isApprox(phi, 1e-12));
  EXPECT_TRUE(rotation_exp(Vec3(1e-10, 0.0, 0.0)).isApprox(Mat3::Identity(), 1e-9));
}

TEST(Pose, IncrementAndDifferenceAreInverse) {
  const Pose a = pose_from_xyz_rpy((Vec6() << 0.1, 0.2, 1.0, 0.1, -0.05, 0.3).finished());
  const Vec6 d = (Vec6() << 0.01, -0.02, 0.03, 0.02, 0.01, -0.04).finished();
  const Pose b = apply_increment(a, d);
  EXPECT_TRUE(pose_difference(b, a).isApprox(d, 1e-12));
  EXPECT_TRUE(b.rotation.isApprox(rotation_exp(d.tail<3>()) * a.rotation, 1e-14));
}

TEST(Pose, SkewIsTheCrossProduct) {
  const Vec3 a(1.0, -2.0, 0.5), b(0.3, 0.7, -1.1);
  EXPECT_TRUE((skew(a) * b).isApprox(a.cross(b), 1e-15));
}

}  // namespace
}  // namespace cdpr

#pragma once
// Fixed-size linear-algebra types shared by every algorithm of the core library.
// Every per-cable vector has one entry per cable, cable i at index i-1.

#include <Eigen/Core>

namespace cdpr {

inline constexpr int kCableCount = 8;  // every reference cell has eight cables
inline constexpr int kDof = 6;         // platform degrees of freedom

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

using CableVector = Eigen::Matrix<double, kCableCount, 1>;          // one value per cable
using CablePoints = Eigen::Matrix<double, 3, kCableCount>;          // one 3-vector per cable (columns)
using WrenchMatrix = Eigen::Matrix<double, kDof, kCableCount>;      // W, columns [e_i; b_i x e_i]
using NullSpaceBasis = Eigen::Matrix<double, kCableCount, 2>;       // N, 8 x (8 - 6)

using Wrench = Vec6;  // [force N; moment N·m] at P in F_b
using Twist = Vec6;   // [linear m/s; angular rad/s] of P in F_b

// Which inverse geometric model describes the cable exit points.
enum class KinematicModel {
  kPoints,   // IGM I: cables leave from fixed points A_i
  kPulleys,  // IGM II: cables leave from 2-DoF swivel pulleys
};

}  // namespace cdpr

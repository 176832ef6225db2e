// agonist: task-space pose errors.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace agonist {

using Vector3d = Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3d = Eigen::Matrix3d;

/// How an orientation error is measured.
enum class OrientationError {
  /// e_r = log(R_d R^T) as a rotation vector in the world frame (the public implementation's
  /// KDL::diff). Its magnitude is the angle of the rotation from R to R_d, in [0, pi].
  rotation_vector,
  /// Differences of XYZ Euler angles wrapped to (-pi, pi] (paper 000 Table 1). The angles are
  /// roll-pitch-yaw about the fixed world axes, R = Rz(yaw) Ry(pitch) Rx(roll), as in URDF and
  /// KDL's GetRPY. The error then depends on the frame the axes are expressed in and is not a
  /// vector: each component goes through its own FIC axis.
  euler_xyz,
};

/// An angle [rad] wrapped to (-pi, pi].
inline double wrap_angle(double angle) noexcept {
  constexpr double pi = 3.14159265358979323846;
  double wrapped = std::remainder(angle, 2.0 * pi);
  if (wrapped <= -pi) wrapped += 2.0 * pi;
  return wrapped;
}

/// The rotation vector w (axis times angle, angle in [0, pi]) of a rotation matrix: exp([w]x) = R.
inline Vector3d rotation_log(const Matrix3d& rotation) noexcept {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  const double sine_half = q.vec().norm();
  if (sine_half < 1e-12) return 2.0 / q.w() * q.vec();
  return (2.0 * std::atan2(sine_half, q.w()) / sine_half) * q.vec();
}

/// Roll, pitch, yaw [rad] with R = Rz(yaw) Ry(pitch) Rx(roll); pitch in [-pi/2, pi/2].
inline Vector3d euler_xyz(const Matrix3d& rotation) noexcept {
  const double pitch = std::atan2(-rotation(2, 0), std::hypot(rotation(0, 0), rotation(1, 0)));
  const double roll = std::atan2(rotation(2, 1), rotation(2, 2));
  const double yaw = std::atan2(rotation(1, 0), rotation(0, 0));
  return Vector3d(roll, pitch, yaw);
}

/// Orientation error [rad] of a measured rotation R from a desired R_d (world frame).
inline Vector3d orientation_error(const Matrix3d& desired, const Matrix3d& measured,
                                  OrientationError mode = OrientationError::rotation_vector) noexcept {
  if (mode == OrientationError::rotation_vector) return rotation_log(desired * measured.transpose());
  const Vector3d difference = euler_xyz(desired) - euler_xyz(measured);
  return difference.unaryExpr([](double angle) { return wrap_angle(angle); });
}

/// The pose error [e_p; e_r] = [p_d - p; orientation_error(R_d, R)] [m; rad].
inline Vector6d pose_error(const Vector3d& desired_position, const Matrix3d& desired_rotation,
                           const Vector3d& position, const Matrix3d& rotation,
                           OrientationError mode = OrientationError::rotation_vector) noexcept {
  Vector6d error;
  error.head<3>() = desired_position - position;
  error.tail<3>() = orientation_error(desired_rotation, rotation, mode);
  return error;
}

}  // namespace agonist

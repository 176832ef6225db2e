// agonist._core: the bindings of include/agonist/pose.hpp.
#include "common.hpp"

namespace agonist::bindings {
void bind_pose(nb::module_& m) {
  nb::enum_<OrientationError>(m, "OrientationError", "How an orientation error is measured.")
      .value("rotation_vector", OrientationError::rotation_vector,
             "log(R_d R^T) as a rotation vector in the world frame, angle in [0, pi].")
      .value("euler_xyz", OrientationError::euler_xyz,
             "Differences of roll-pitch-yaw about the fixed axes, wrapped to (-pi, pi] (paper 000 Table 1).");

  m.def("wrap_angle", &wrap_angle, "angle"_a, "An angle [rad] wrapped to (-pi, pi].");
  m.def("rotation_log", &rotation_log, "rotation"_a,
        "The rotation vector (axis times angle in [0, pi]) of a rotation matrix.");
  m.def("euler_xyz", &euler_xyz, "rotation"_a,
        "Roll, pitch, yaw [rad] about the fixed axes, R = Rz(yaw) Ry(pitch) Rx(roll).");
  m.def("orientation_error", [](const Matrix3d& desired, const Matrix3d& measured, nb::handle mode) {
          return orientation_error(desired, measured, parse_orientation(mode));
        }, "desired"_a, "measured"_a, "mode"_a = "rotation_vector",
        "Orientation error [rad] in the world frame: 'rotation_vector' log(R_d R^T) or\n"
        "'euler_xyz' (differences of roll-pitch-yaw, wrapped).");
  m.def("pose_error", [](const Vector3d& desired_position, const Matrix3d& desired_rotation,
                         const Vector3d& position, const Matrix3d& rotation, nb::handle mode) {
          return pose_error(desired_position, desired_rotation, position, rotation, parse_orientation(mode));
        }, "desired_position"_a, "desired_rotation"_a, "position"_a, "rotation"_a,
        "mode"_a = "rotation_vector", "[p_d - p; orientation_error(R_d, R)] in [m; rad].");
}

}  // namespace agonist::bindings

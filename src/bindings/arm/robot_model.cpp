// agonist._core: the bindings of include/agonist/arm/robot_model.hpp. Pinocchio's own Python
// bindings are Boost.Python, so this module loads the model itself and speaks NumPy only.
#include <memory>

#include <nanobind/stl/shared_ptr.h>

#include "agonist/arm/robot_model.hpp"
#include "common.hpp"

namespace agonist::bindings {

namespace {

Eigen::Index checked_frame(const RobotModel& model, Eigen::Index frame) {
  const auto count = static_cast<Eigen::Index>(model.frame_names().size());
  if (frame < 0 || frame >= count)
    detail::throw_config_error("RobotModel", "frame", "in [0, " + std::to_string(count) + ")", static_cast<double>(frame));
  return frame;
}

VectorX factors(nb::handle values, Eigen::Index joints) {
  VectorX vector = to_vector(values);
  if (vector.size() == 1) return VectorX::Constant(joints, vector[0]);
  return vector;
}

}  // namespace

void bind_robot_model(nb::module_& m) {
  nb::class_<RobotModel>(m, "RobotModel",
                         "The controller's model of a fixed-base robot (Pinocchio C++), read from an MJCF or\n"
                         "URDF file. update(q, dq) once per tick; then frame positions [m], rotations,\n"
                         "world-aligned Jacobians [v; w] = J dq with point offsets [m] in the frame's axes,\n"
                         "M(q) [kg m^2] and g(q) [N m].")
      .def_static("load", &RobotModel::load, "path"_a, "Reads an MJCF (.xml) or URDF (.urdf) file.")
      .def("scaled", [](const RobotModel& model, nb::handle lengths, nb::handle masses) {
             return model.scaled(factors(lengths, model.nv()), factors(masses, model.nv()));
           }, "lengths"_a = 1.0, "masses"_a = 1.0,
           "A copy with every link's lengths and masses scaled (a factor, or one per joint).")
      .def("copy", [](const RobotModel& model) { return RobotModel(model); }, "An independent copy.")
      .def_prop_ro("nq", &RobotModel::nq)
      .def_prop_ro("nv", &RobotModel::nv)
      .def_prop_ro("source", &RobotModel::source)
      .def_prop_ro("joint_names", &RobotModel::joint_names)
      .def_prop_ro("frame_names", &RobotModel::frame_names)
      .def("frame_id", &RobotModel::frame_id, "name"_a)
      .def("joint_index", &RobotModel::joint_index, "name"_a)
      .def("neutral", &RobotModel::neutral)
      .def_prop_ro("lower_limits", &RobotModel::lower_limits, "Joint position lower limits [rad].")
      .def_prop_ro("upper_limits", &RobotModel::upper_limits, "Joint position upper limits [rad].")
      .def_prop_ro("effort_limits", &RobotModel::effort_limits, "The file's |tau| limits [N m].")
      .def("update", [](RobotModel& model, const VectorRef& q, const VectorRef& dq) {
             require_size("RobotModel.update", "q", model.nq(), q.size());
             require_size("RobotModel.update", "dq", model.nv(), dq.size());
             if (!model.update(q, dq)) throw ConfigError("RobotModel.update: q and dq must be finite");
           }, "q"_a, "dq"_a, "Sets q [rad], dq [rad/s] and computes this tick's kinematics.")
      .def_prop_ro("q", [](const RobotModel& model) { return VectorX(model.q()); })
      .def_prop_ro("dq", [](const RobotModel& model) { return VectorX(model.dq()); })
      .def_prop_ro("updates", &RobotModel::updates)
      .def("frame_position", [](const RobotModel& model, Eigen::Index frame, const Vector3d& offset) {
             return model.frame_position(checked_frame(model, frame), offset);
           }, "frame"_a, "offset"_a = Vector3d::Zero(), "World position [m] of a point fixed on a frame.")
      .def("frame_rotation", [](const RobotModel& model, Eigen::Index frame) {
             return model.frame_rotation(checked_frame(model, frame));
           }, "frame"_a)
      .def("frame_in_joint", [](const RobotModel& model, Eigen::Index frame) {
             return Eigen::Matrix4d(model.frame_in_joint(checked_frame(model, frame)));
           }, "frame"_a, "The frame's fixed placement in its joint's frame (4 x 4 homogeneous [m]).")
      .def("frame_jacobian", [](const RobotModel& model, Eigen::Index frame, const Vector3d& offset) {
             RobotModel::Matrix6X jacobian(6, model.nv());
             model.frame_jacobian(checked_frame(model, frame), offset, jacobian);
             return MatrixX(jacobian);
           }, "frame"_a, "offset"_a = Vector3d::Zero(), "The 6 x nv world-aligned Jacobian of a point on a frame.")
      .def("mass_matrix", [](const RobotModel& model) { return MatrixX(model.mass_matrix()); })
      .def("gravity", [](const RobotModel& model) { return VectorX(model.gravity()); })
      .def("nonlinear_effects", [](const RobotModel& model) { return VectorX(model.nonlinear_effects()); })
      .def("__repr__", [](const RobotModel& model) {
             return "RobotModel('" + model.source() + "', " + std::to_string(model.nv()) + " joints)";
           });
}

}  // namespace agonist::bindings

// agonist control tree: Franka's Cartesian impedance example controller as a composition, the
// third baseline beside superposition and nullspace projection (compositions.hpp).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "agonist/damped_projection.hpp"
#include "agonist/arm/compositions.hpp"

namespace agonist {

/// tau = J^T F + (I - J^T (J^T)^#) tau_ns (+ C(q, dq) dq): the Cartesian impedance of
/// libfranka's example controller. The task is typically a FrameTask with a LinearImpedance,
/// F = K (x_d - x) - D J dq (the example: K = 200 N/m and 10 N m/rad, D = 2 sqrt(K)); the
/// posture a JointTask with a LinearImpedance, tau_ns = K_ns (q_d - q) - 2 sqrt(K_ns) dq. The
/// posture torque goes through the damped pseudo-inverse projector of DampedNullspaceProjector
/// (J^# = J^T (J J^T + lambda^2 I)^-1, lambda = 0.2), which stays bounded at singular postures;
/// with `coriolis` the model's C(q, dq) dq is added, as the example does. Gravity is not added
/// (the arm's own compensation carries it, as on a Franka): a tree that needs it superimposes a
/// GravityCompensation. A non-finite Jacobian drops the posture torque and raises
/// projection_fault.
class CartesianImpedance : public detail::WithProjector<DampedNullspaceProjector<>> {
 public:
  CartesianImpedance(TaskPtr task, NodePtr posture, double damping = 0.2, bool coriolis = true)
      : WithProjector("cartesian_impedance", std::vector<NodePtr>{task, posture},
                      DampedNullspaceProjector<>(task ? task->rows() : 1, task ? task->joints() : 1, damping), false),
        task_(std::move(task)),
        coriolis_(coriolis) {
    detail::require_parts(parts_, "CartesianImpedance", "task and posture");
    posture_torque_ = Eigen::VectorXd::Zero(joints());
  }

  void update(const TickContext& context) noexcept override {
    update_parts(context);
    const Eigen::MatrixXd& nullspace = projector_.update(task_->jacobian());
    posture_torque_ = parts_[1]->torque();
    torque_ = task_->torque();
    torque_.noalias() += nullspace * posture_torque_;
    if (coriolis_) torque_ += context.model.nonlinear_effects() - context.model.gravity();
  }
  const TaskPtr& task() const noexcept { return task_; }
  const NodePtr& posture() const noexcept { return parts_[1]; }
  bool coriolis() const noexcept { return coriolis_; }

 private:
  TaskPtr task_;
  bool coriolis_;
  Eigen::VectorXd posture_torque_;
};

}  // namespace agonist

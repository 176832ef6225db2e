// The forces a simulated world applies at every physics step (a spring, a constraint), and what
// its force sensor reads from them: agonist.sim's JointSpringDamper and RadialSpringDamper. Both
// loops of agonist.sim.simulate call these same functions, the Python loop through the binding,
// so their traces agree to the last bit. Allocation-free after construction.
#pragma once

#include <Eigen/Core>
#include <mujoco/mujoco.h>

namespace agonist::sim {

/// A generalised force added to qfrc_applied before each physics step, and its sensor reading.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Adds this environment's generalised force to data->qfrc_applied; reads the kinematics of
  /// the current mj_step1.
  virtual void apply(const mjModel* model, mjData* data) = 0;
  /// The world's force sensor value from this environment [N or N m].
  virtual double reading(const mjModel* model, const mjData* data) = 0;
};

/// A spring-damper on one hinge, tau = -(K (theta - theta_c) + D dtheta) (paper 001's
/// environment); unilateral, a contact in front of the joint that acts only while
/// theta > theta_c and only pushes. The reading is the torque the joint applies to it.
class JointSpringDamper final : public Environment {
 public:
  /// `dof` and `qpos` are the joint's addresses in qvel and qpos; K [N m/rad], D [N m s/rad],
  /// theta_c [rad].
  JointSpringDamper(const mjModel* model, int dof, int qpos, double stiffness, double damping,
                    double contact_angle, bool unilateral);
  void apply(const mjModel* model, mjData* data) override;
  double reading(const mjModel* model, const mjData* data) override;

 private:
  double spring_torque(const mjData* data) const;
  int dof_, qpos_;
  double stiffness_, damping_, contact_angle_;
  bool unilateral_;
};

/// Paper 002's crank: a spring-damper that pulls a point of a body radially towards a circle of
/// radius R about a vertical axis through `center`, free along z. The force on the point is
/// -(K (r - R) + D dr/dt) r_hat in the horizontal plane; the reading is
/// f_n = K (r - R) + D dr/dt [N], outward positive.
class RadialSpringDamper final : public Environment {
 public:
  /// `offset` [m] in the frame of `body`; `center` [m]; R [m] > 0; K [N/m], D [N s/m].
  RadialSpringDamper(const mjModel* model, int body, const Eigen::Vector3d& offset, const Eigen::Vector3d& center,
                     double radius, double stiffness, double damping);
  void apply(const mjModel* model, mjData* data) override;
  double reading(const mjModel* model, const mjData* data) override;

 private:
  /// The handle point, r_hat, r and dr/dt at the current kinematics.
  struct Radial {
    Eigen::Vector3d point, direction;
    double radius, rate;
  };
  Radial radial(const mjModel* model, const mjData* data);
  double normal_force(const Radial& at) const { return stiffness_ * (at.radius - radius_) + damping_ * at.rate; }

  int body_;
  Eigen::Vector3d offset_, center_;
  double radius_, stiffness_, damping_;
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jacobian_;  ///< mj_jac's translation rows
};

}  // namespace agonist::sim

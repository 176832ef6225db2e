// agonist model layer: the controller's belief about the robot (Pinocchio C++ behind an
// Eigen-only interface). Frame placements, Jacobians with point offsets, M(q) and g(q) of a
// fixed-base arm read from an MJCF or URDF file. Link the CMake target agonist::model.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace agonist {

/// A fixed-base robot as the controller models it. Loading throws ConfigError (with the file
/// and the parser's message); every per-tick call is noexcept and allocates nothing.
///
/// Once per tick, update(q, dq) computes the kinematics that every task then reads: frame
/// placements and the joint Jacobians. M(q), g(q) and the nonlinear effects are computed on
/// first request in a tick and kept until the next update. Units: SI, angles in rad.
/// Jacobians are geometric and world-aligned (Pinocchio's LOCAL_WORLD_ALIGNED), rows
/// [linear; angular]; a point offset is given in the frame's own axes.
class RobotModel {
 public:
  using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

  /// Reads an MJCF (.xml) or URDF (.urdf) file.
  static RobotModel load(const std::string& path);

  RobotModel(const RobotModel& other);
  RobotModel& operator=(const RobotModel& other);
  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;
  ~RobotModel();

  /// A copy whose model is wrong on purpose (model-error studies): every link's offsets, centre
  /// of mass and frame placements scaled by lengths[j] and its mass and rotational inertia by
  /// masses[j] (inertia by masses x lengths^2, as for a link stretched uniformly); one factor
  /// per joint, for the link it moves. Throws ConfigError unless every factor is finite and > 0.
  RobotModel scaled(const Eigen::VectorXd& lengths, const Eigen::VectorXd& masses) const;

  Eigen::Index nq() const noexcept;
  Eigen::Index nv() const noexcept;
  /// The file the model was read from (and the scaling, for a scaled copy).
  const std::string& source() const noexcept;
  const std::vector<std::string>& joint_names() const noexcept;
  const std::vector<std::string>& frame_names() const noexcept;
  /// The index of the first frame with this name; ConfigError listing the frames otherwise.
  Eigen::Index frame_id(const std::string& name) const;
  /// The index of the joint with this name (0 .. nv-1); ConfigError listing the joints otherwise.
  Eigen::Index joint_index(const std::string& name) const;
  Eigen::VectorXd neutral() const;
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  /// The model's |tau| limits [N m] (the file's effort limits).
  Eigen::VectorXd effort_limits() const;

  /// Sets q [rad] and dq [rad/s] and computes the kinematics of this tick. Inputs of the wrong
  /// size or not finite leave the model at its last state and return false.
  bool update(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dq) noexcept;
  const Eigen::VectorXd& q() const noexcept;
  const Eigen::VectorXd& dq() const noexcept;
  /// Counts the updates that succeeded (a task can tell a fresh tick from a repeated read).
  std::uint64_t updates() const noexcept;

  /// World position [m] of a frame's origin (id unchecked: ids come from frame_id).
  Eigen::Vector3d frame_position(Eigen::Index frame) const noexcept;
  /// World position [m] of a point at `offset` [m] (in the frame's own axes) fixed on a frame.
  Eigen::Vector3d frame_position(Eigen::Index frame, const Eigen::Vector3d& offset) const noexcept;
  /// World orientation of a frame.
  Eigen::Matrix3d frame_rotation(Eigen::Index frame) const noexcept;
  /// Both at once, from one placement of the frame: the world position [m] of the point at
  /// `offset` [m] on it, and its orientation (what a frame task reads every tick).
  void frame_pose(Eigen::Index frame, const Eigen::Vector3d& offset, Eigen::Vector3d& position,
                  Eigen::Matrix3d& rotation) const noexcept;
  /// A frame's fixed placement in the frame of the joint that moves it (4 x 4 homogeneous [m]).
  Eigen::Matrix4d frame_in_joint(Eigen::Index frame) const noexcept;
  /// The 6 x nv Jacobian of a frame's point at `offset` [m]: [v; w] = J dq. `out` must be
  /// 6 x nv (a wrong size is left untouched and returns false).
  bool frame_jacobian(Eigen::Index frame, const Eigen::Vector3d& offset, Eigen::Ref<Matrix6X> out) const noexcept;

  /// M(q) [kg m^2], symmetric, with the model's armature.
  const Eigen::MatrixXd& mass_matrix() const noexcept;
  /// g(q) [N m]: tau = g(q) holds the arm still.
  const Eigen::VectorXd& gravity() const noexcept;
  /// C(q, dq) dq + g(q) [N m].
  const Eigen::VectorXd& nonlinear_effects() const noexcept;

 private:
  struct Implementation;
  explicit RobotModel(std::unique_ptr<Implementation> implementation);
  std::unique_ptr<Implementation> implementation_;
};

}  // namespace agonist

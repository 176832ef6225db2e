// A control tree on the project's LWR 4+ model shared by the tree tests: an end-effector 6-D FIC,
// an elbow 3-D FIC and a joint impedance, with targets at a posture q0.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agonist/agonist.hpp"
#include "agonist/arm/controller.hpp"
#include "source_paths.hpp"

namespace agonist::testing {

/// The LWR 4+'s torque limits [N m] (the model file's actuator ranges, which Pinocchio does not read).
inline Eigen::VectorXd lwr4_torque_limits() {
  return (Eigen::VectorXd(7) << 176, 176, 100, 100, 100, 38, 38).finished();
}

struct TreeFixture {
  std::shared_ptr<RobotModel> model =
      std::make_shared<RobotModel>(RobotModel::load(agonist_test::models_dir() + "/kuka_lwr4.xml"));
  Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0).finished();
  Eigen::VectorXd torque_limits = lwr4_torque_limits();
  std::shared_ptr<FractalImpedance<>> ee_law = std::make_shared<FractalImpedance<>>(std::vector<Profile>{
      Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(5000, 0.005, 0.006, 150),
      Sigmoid(100, 0.057, 0.63, 100), Sigmoid(100, 0.057, 0.63, 100), Sigmoid(100, 0.057, 0.63, 100)});
  std::shared_ptr<FractalImpedance<>> elbow_law =
      std::make_shared<FractalImpedance<>>(std::vector<Profile>(3, Sigmoid(5000, 0.01, 0.011, 50)));
  std::shared_ptr<LinearImpedance<>> joint_law = std::make_shared<LinearImpedance<>>(
      LinearImpedance<>::diagonal(Eigen::VectorXd::Constant(7, 10.0), Eigen::VectorXd::Constant(7, 1.0)));
  std::shared_ptr<FrameTask> ee;
  std::shared_ptr<FrameTask> elbow;
  std::shared_ptr<JointTask> joints;

  TreeFixture() {
    using A = FrameAxis;
    ee = std::make_shared<FrameTask>(*model, "flange", TaskLaw(ee_law), std::vector<A>{A::x, A::y, A::z, A::rx, A::ry, A::rz});
    elbow = std::make_shared<FrameTask>(*model, "link4", TaskLaw(elbow_law), std::vector<A>{A::x, A::y, A::z});
    joints = std::make_shared<JointTask>(*model, TaskLaw(joint_law), std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5, 6});
    model->update(q0, Eigen::VectorXd::Zero(7));
    const Eigen::Index flange = model->frame_id("flange"), link4 = model->frame_id("link4");
    ee->set_target_position(model->frame_position(flange));
    ee->set_target_rotation(model->frame_rotation(flange));
    elbow->set_target_position(model->frame_position(link4));
    joints->set_target(q0);
  }

  RobotState state(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) const {
    RobotState s;
    s.q = q;
    s.dq = dq;
    return s;
  }
};

}  // namespace agonist::testing

// Rung 4: nullspace projection, at one posture. Two tasks on the KUKA LWR 4+ disagree: the end
// effector is pulled 2 cm along x [m] by an FIC, and a posture task (a joint-space linear
// impedance, paper 002 eq. 14) pulls joint 1 by 0.3 rad [rad]. Superposed (rung 3), the posture
// torque tau_2 [N m] also pushes the end effector. Projected into the end effector's nullspace,
//
//     tau = tau_1 + N tau_2,   N = I - J^T (J#)^T,   J# = W^-1 J^T (J W^-1 J^T)^-1   (paper 002)
//
// the posture task keeps only what the end effector does not feel, in the sense the weighting W
// chooses: with W = I the posture torque exerts no force at the end effector
// (f = (J J^T)^-1 J tau, the force [N] whose J^T f best matches tau); with W = M(q), the mass
// matrix, it causes no acceleration of the end effector (a = J M^-1 tau [m/s^2], from rest). This
// prints both for the posture part tau - tau_1 of each composition. No simulation: one tick at q0
// with dq = 0. 04_nullspace_projection.py is the same program in Python and prints the same lines.
//
// Usage: 04_nullspace_projection [MJCF file]   (default: the bundled kuka_lwr4.xml)
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <agonist/arm/controller.hpp>

namespace {

using agonist::NodePtr;
using agonist::RobotModel;

int run(const std::string& path) {
  Eigen::VectorXd q0(7), posture_step(7);
  q0 << 0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0;               // the posture [rad]
  posture_step << 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0;      // the posture task's target, from q0 [rad]
  const Eigen::Vector3d ee_step(0.02, 0.0, 0.0);          // the end effector's target, from where it is [m]

  auto robot = std::make_shared<RobotModel>(RobotModel::load(path));
  const Eigen::VectorXd still = Eigen::VectorXd::Zero(7);
  robot->update(q0, still);
  const Eigen::Index flange = robot->frame_id("flange");
  const Eigen::Vector3d ee_target = robot->frame_position(flange) + ee_step;

  // The primary task: the flange's position, an FIC (K_0 [N/m], x_0 [m], x_b [m], F_max [N]).
  const auto end_effector = [&] {
    const agonist::Sigmoid profile(2000.0, 0.01, 0.012, 60.0);
    agonist::FicOptions options;
    options.damping = 20.0;
    auto law = std::make_shared<agonist::FractalImpedanceX>(std::vector<agonist::Profile>(3, profile), options);
    auto task = std::make_shared<agonist::FrameTask>(
        *robot, "flange", law,
        std::vector<agonist::FrameAxis>{agonist::FrameAxis::x, agonist::FrameAxis::y, agonist::FrameAxis::z});
    task->set_target_position(ee_target);
    return task;
  };
  // The secondary task: every joint towards q0 + posture_step, K = 50 N m/rad, B = 5 N m s/rad.
  const auto posture = [&] {
    auto law = std::make_shared<agonist::LinearImpedance<Eigen::Dynamic>>(
        agonist::LinearImpedance<Eigen::Dynamic>::diagonal(Eigen::VectorXd::Constant(7, 50.0),
                                                           Eigen::VectorXd::Constant(7, 5.0)));
    auto task = std::make_shared<agonist::JointTask>(*robot, law, std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5, 6});
    task->set_target(q0 + posture_step);
    return task;
  };

  const auto projection = [&](agonist::Weighting weighting) {
    return std::make_shared<agonist::NullspaceProjection>(std::vector<agonist::TaskPtr>{end_effector()},
                                                          std::vector<NodePtr>{posture()}, weighting);
  };
  const std::vector<std::pair<std::string, NodePtr>> compositions = {
      {"end effector alone", std::make_shared<agonist::Superposition>(std::vector<NodePtr>{end_effector()})},
      {"superposition", std::make_shared<agonist::Superposition>(std::vector<NodePtr>{end_effector(), posture()})},
      {"projection, W = I", projection(agonist::Weighting::identity)},
      {"projection, W = M(q)", projection(agonist::Weighting::mass)},
  };
  agonist::RobotState state;
  state.q = q0;
  state.dq = still;
  std::vector<Eigen::VectorXd> torques;
  for (const auto& composition : compositions) {
    agonist::Controller controller(robot, composition.second);
    torques.push_back(controller.torque(state));
  }
  RobotModel::Matrix6X full(6, 7);
  robot->frame_jacobian(flange, Eigen::Vector3d::Zero(), full);
  const Eigen::MatrixXd jacobian = full.topRows<3>();  // translation rows [m/rad]
  const Eigen::MatrixXd mass = robot->mass_matrix();   // M(q0) [kg m^2]
  const Eigen::VectorXd& tau_1 = torques.front();
  std::printf("%-22s %12s %14s %10s %14s\n", "composition", "|tau| [N m]", "|tau - tau_1|", "force [N]",
              "accel [m/s^2]");
  for (std::size_t i = 0; i < compositions.size(); ++i) {
    const Eigen::VectorXd posture_part = torques[i] - tau_1;
    const Eigen::Vector3d force = (jacobian * jacobian.transpose()).ldlt().solve(jacobian * posture_part);
    const Eigen::Vector3d acceleration = jacobian * mass.ldlt().solve(posture_part);
    std::printf("%-22s %12.4f %14.4f %10.4f %14.4f\n", compositions[i].first.c_str(), torques[i].norm(),
                posture_part.norm(), force.norm(), acceleration.norm());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc > 1 ? argv[1] : std::string(AGONIST_MODELS_DIR) + "/kuka_lwr4.xml");
  } catch (const std::exception& error) {
    std::fprintf(stderr, "04_nullspace_projection: %s\n", error.what());
    return 1;
  }
}

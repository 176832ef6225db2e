// Rung 3: an arm with two FIC tasks superposed, simulated in MuJoCo. The KUKA LWR 4+ (7 joints,
// bundled MJCF model) starts at rest; its end effector ("flange") is sent 5 cm sideways and 3 cm
// down [m] while its orientation is held, and its elbow ("link4") is held where it starts. Each
// task is an FIC on its frame (h = FIC(x_d - x), a wrench [N, N m]) mapped to joint torques by
// its Jacobian, and the torques are summed (superposition, paper 000 eq. 8):
//
//     tau = J_ee^T h_ee + J_elbow^T h_elbow
//
// The arm compensates its own gravity, as KUKA's and Franka's torque interfaces do. The loop runs
// at 1 kHz [Hz]: read q [rad] and dq [rad/s], compute tau [N m], hold it over the physics steps
// of one tick. Every 100 ms it prints the true errors (MuJoCo's kinematics, not the controller's
// model) [mm] and the largest joint torque [N m]. The two tasks compete (the elbow has to move for
// the hand to reach its target), so both settle a few millimetres off, where their torques
// balance. 03_arm_superposition.py is the same program in Python and prints the same lines.
//
// Usage: 03_arm_superposition [MJCF file]   (default: the bundled kuka_lwr4.xml)
#include <cstdio>
#include <exception>
#include <memory>
#include <vector>

#include <agonist/arm/controller.hpp>

#include "mujoco_world.hpp"

namespace {

using agonist::FrameAxis;

/// An FIC with the same profile and damping D on every axis.
std::shared_ptr<agonist::FractalImpedanceX> fic(const std::vector<agonist::Profile>& profiles,
                                                const std::vector<double>& damping) {
  std::vector<agonist::FicOptions> options(profiles.size());
  for (std::size_t i = 0; i < profiles.size(); ++i) options[i].damping = damping[i];
  return std::make_shared<agonist::FractalImpedanceX>(profiles, options);
}

int run(const std::string& path) {
  const double rate = 1000.0, duration = 1.5;  // control rate [Hz], simulated time [s]
  Eigen::VectorXd q0(7);
  q0 << 0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0;          // start posture [rad]
  const Eigen::Vector3d step(0.0, 0.05, -0.03);      // the end effector's target, from where it starts [m]

  auto robot = std::make_shared<agonist::RobotModel>(agonist::RobotModel::load(path));  // the controller's model
  examples::WorldOptions world_options;
  world_options.robot_gravity_compensation = true;
  examples::World world(path, world_options);  // the simulated truth (MuJoCo)

  // End effector: 6 axes (x, y, z [m], then rotation [rad]); elbow: 3 (position only). A Sigmoid
  // is (stiffness K_0, linear_limit x_0, saturation x_b, max_force F_max), as in rung 1.
  const agonist::Sigmoid translation(2000.0, 0.01, 0.012, 60.0);  // N/m, m, m, N
  const agonist::Sigmoid rotation(60.0, 0.1, 0.6, 20.0);          // N m/rad, rad, rad, N m
  auto ee = std::make_shared<agonist::FrameTask>(
      *robot, "flange",
      fic({translation, translation, translation, rotation, rotation, rotation}, {20, 20, 20, 2, 2, 2}),
      std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z, FrameAxis::rx, FrameAxis::ry, FrameAxis::rz});
  const agonist::Sigmoid elbow_profile(1000.0, 0.02, 0.022, 30.0);
  auto elbow = std::make_shared<agonist::FrameTask>(*robot, "link4",
                                                    fic({elbow_profile, elbow_profile, elbow_profile}, {10, 10, 10}),
                                                    std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z});
  const auto superposition = std::make_shared<agonist::Superposition>(std::vector<agonist::NodePtr>{ee, elbow});
  agonist::Controller controller(robot, superposition);

  // The targets, from the model at the start posture.
  robot->update(q0, Eigen::VectorXd::Zero(7));
  const Eigen::Vector3d ee_target = robot->frame_position(robot->frame_id("flange")) + step;
  const Eigen::Vector3d elbow_target = robot->frame_position(robot->frame_id("link4"));
  ee->set_target_position(ee_target);
  ee->set_target_rotation(robot->frame_rotation(robot->frame_id("flange")));
  elbow->set_target_position(elbow_target);

  world.reset(q0);
  const int steps = examples::physics_steps_per_tick(rate, world.timestep());
  std::printf("%6s %30s %27s %16s\n", "t [s]", "end effector error x y z [mm]", "elbow error x y z [mm]",
              "max |tau| [N m]");
  agonist::RobotState state;
  for (int k = 0; k <= static_cast<int>(rate * duration); ++k) {
    state.q = world.q();  // the sensors: ideal here
    state.dq = world.dq();
    ++state.sequence;
    const Eigen::VectorXd& tau = controller.torque(state);
    if (k % 100 == 0) {
      const Eigen::Vector3d ee_error = (ee_target - world.position("flange", state.q)) * 1e3;
      const Eigen::Vector3d elbow_error = (elbow_target - world.position("elbow", state.q)) * 1e3;
      std::printf("%6.2f %10.3f%10.3f%10.3f %9.3f%9.3f%9.3f %16.3f\n", k / rate, ee_error.x(), ee_error.y(),
                  ee_error.z(), elbow_error.x(), elbow_error.y(), elbow_error.z(), tau.cwiseAbs().maxCoeff());
    }
    world.step(tau, steps);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(examples::model_path(argc, argv, "kuka_lwr4"));
  } catch (const std::exception& error) {
    std::fprintf(stderr, "03_arm_superposition: %s\n", error.what());
    return 1;
  }
}

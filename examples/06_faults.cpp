// Rung 6: faults, caught by the output stage. The KUKA LWR 4+ (bundled MJCF model, simulated in
// MuJoCo, compensating its own gravity) moves joints 2 and 4 by 0.2 rad [rad] under a joint-space
// FIC, through an output stage: the last step before a real torque interface, which saturates
// every command at the joint limits [N m], limits its rate [N m/s], and latches a safe mode with
// the first reason it finds: a damping of the joints, tau = -D_safe dq, while dq can be trusted,
// else the last command ramped to zero (a real arm's brakes take over from there). The same move
// runs three times at 1 kHz [Hz]:
//   healthy       the sensors are fine;
//   nan_burst     from 0.2 s, five readings of dq [rad/s] are NaN (a corrupted packet);
//   frozen_state  from 0.2 s, the driver keeps sending the same reading with the same sequence
//                 number (a hung bus): the watchdog trips after 10 repeats.
// Every 100 ms it prints the output stage's fault reason, the largest command [N m] and the arm's
// largest joint speed [rad/s]; at the end, how many ticks each stage acted on.
// 06_faults.py is the same program in Python and prints the same lines.
//
// Usage: 06_faults [MJCF file]   (default: the bundled kuka_lwr4.xml)
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <agonist/arm/controller.hpp>

#include "mujoco_world.hpp"

namespace {

constexpr double kRate = 1000.0, kDuration = 0.6;  // control rate [Hz], simulated time [s]
constexpr int kFaultTick = 200;                    // the fault starts 0.2 s in

void run(const std::string& path, const std::string& fault) {
  Eigen::VectorXd q0(7), move(7);
  q0 << 0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0;  // start posture [rad]
  move << 0.0, 0.2, 0.0, 0.2, 0.0, 0.0, 0.0;  // the target, from q0 [rad]
  auto robot = std::make_shared<agonist::RobotModel>(agonist::RobotModel::load(path));  // the controller's model

  // One FIC axis per joint: K_0 300 N m/rad up to 0.1 rad, F_max 40 N m; D 10 N m s/rad.
  agonist::FicOptions options;
  options.damping = 10.0;
  auto law = std::make_shared<agonist::FractalImpedanceX>(
      std::vector<agonist::Profile>(7, agonist::Sigmoid(300.0, 0.1, 0.12, 40.0)), options);
  auto joints = std::make_shared<agonist::JointTask>(*robot, law, std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5, 6});
  joints->set_target(q0 + move);
  examples::WorldOptions world_options;
  world_options.robot_gravity_compensation = true;
  examples::World world(path, world_options);  // the simulated truth
  // The output stage at 1 kHz, on the arm's torque limits, with its defaults (1000 N m/s).
  agonist::OutputStageOptions stage;
  stage.period = 1.0 / kRate;
  stage.torque_limits = world.torque_limits();
  agonist::Controller controller(robot, joints, stage);

  world.reset(q0);
  const int steps = examples::physics_steps_per_tick(kRate, world.timestep());
  std::printf("run %s\n", fault.c_str());
  agonist::RobotState reading;
  for (int k = 0; k <= static_cast<int>(kRate * kDuration); ++k) {
    const bool frozen = fault == "frozen_state" && k >= kFaultTick;
    if (!frozen) {  // a frozen driver sends its last reading again, sequence number included
      reading.q = world.q();
      reading.dq = world.dq();
      reading.sequence = static_cast<std::uint64_t>(k) + 1;
    }
    if (fault == "nan_burst" && k >= kFaultTick && k < kFaultTick + 5)
      reading.dq.setConstant(std::numeric_limits<double>::quiet_NaN());
    const Eigen::VectorXd& tau = controller.torque(reading);
    if (k % 100 == 0)
      std::printf("  t %4.2f s  fault %-16s max |tau| %8.3f N m  max |dq| %7.4f rad/s\n", k / kRate,
                  agonist::fault_name(controller.fault()), tau.cwiseAbs().maxCoeff(), world.dq().cwiseAbs().maxCoeff());
    world.step(tau, steps);
  }
  const agonist::OutputStageCounts& counts = controller.output_stage()->counts();
  std::printf("  counts ticks=%llu non_finite=%llu repeated_state=%llu stale=%llu saturated=%llu rate_limited=%llu "
              "safe_mode=%llu stalled=%llu\n",
              static_cast<unsigned long long>(counts.ticks), static_cast<unsigned long long>(counts.non_finite),
              static_cast<unsigned long long>(counts.repeated_state), static_cast<unsigned long long>(counts.stale),
              static_cast<unsigned long long>(counts.saturated), static_cast<unsigned long long>(counts.rate_limited),
              static_cast<unsigned long long>(counts.safe_mode), static_cast<unsigned long long>(counts.stalled));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string path = examples::model_path(argc, argv, "kuka_lwr4");
    for (const char* fault : {"healthy", "nan_burst", "frozen_state"}) run(path, fault);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "06_faults: %s\n", error.what());
    return 1;
  }
}

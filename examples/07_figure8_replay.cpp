// Rung 7: paper 000's figure-of-8 on the LWR 4+, replayed with no Python: the MuJoCo world through
// its C API, the agonist control tree (end-effector 6-D FIC + elbow 3-D FIC, superimposed,
// model-free, paper 000 eq. 8) and the references of a plan file that 07_figure8_replay.py writes
// after running the same experiment in Python (it needs the reproduction app, agonist[experiments]).
//
// For every law in the plan it replays agonist.sim.simulate on the papers' plant (ideal sensors):
// the world built as agonist.sim.World builds it, reset to q(0) at rest, then per tick k the true
// q, dq go to Controller::torque, the torque goes to ctrl and is held over the plan's mj_step
// calls. It prints, per law,
//   rmse_mm law=<name> x=<mm> y=<mm> z=<mm>   the end-effector RMSE on the true state
//   latency_us law=<name> p50=... p99=... max=...   Controller::torque alone (steady_clock)
//   histogram_us law=<name> <1:n 1-2:n ...   the same ticks in power-of-two buckets
// The RMSE line is the one 07_figure8_replay.py prints: the same compiled tick on the same inputs.
// Then the same run as a real 1 kHz loop would make it, with the output stage after the tree
// (saturation at the model's torque limits, 1000 N m/s with a soft start, the watchdog on the
// state's sequence number, safe mode), printing
//   rmse_staged_mm law=<name>+stage x=... y=... z=...
//   output_stage law=<name>+stage saturated=<ticks> rate_limited=<ticks> safe_mode=<ticks> fault=<reason>
//   latency_us law=<name>+stage ...   the tick with its output stage
//
// Usage: 07_figure8_replay PLAN_FILE
//
// Plan file format (version 1; little-endian; u32/u64 unsigned integers, f64 IEEE doubles; a
// string is a u32 byte count followed by its UTF-8 bytes, no terminator):
//   8 bytes   magic "AGF8PLAN"
//   u32       version (1)
//   u32       n, the joints
//   u64       N, the control ticks
//   f64       control rate [Hz]
//   f64       physics timestep [s]
//   u32       physics steps per control tick (mj_step calls, ctrl held over them)
//   u32       flags: bit 0 the arm's own gravity compensation (World), bit 1 the controller's g(q)
//   f64 x 2   joint friction added by World: viscous [N m s/rad], Coulomb [N m]
//   u64       the first measured tick (every tick from it to the end enters the RMSE)
//   string    the MJCF file (MuJoCo's world and the controller's Pinocchio model)
//   string    the end-effector frame (a site or body in MuJoCo, a frame in Pinocchio)
//   string    the elbow frame
//   u32       the end-effector orientation error: 0 rotation_vector, 1 euler_xyz
//   f64 x n   q(0) [rad] (dq(0) = 0)
//   f64 x n   the model's length factors, f64 x n its mass factors (RobotModel::scaled)
//   u32       L, the laws; then per law:
//     string  its name ("papers" or "sampled-data")
//     9 axes: end-effector x, y, z, rx, ry, rz, then elbow x, y, z; each
//       u32 profile kind (0 sigmoid, 1 linear), f64 K_0, x_0, x_b, F_max, S,
//       u32 rule (0 original, 1 antagonist), f64 v_rest, u32 rest phase (0 diverging,
//       1 unchanged), f64 D, f64 hold period T, f64 delay d [ticks]
//   N rows of 24 f64, the references of tick k:
//     p_d (3) [m], R_d (9, row-major), v_d (3) [m/s], w_d (3) [rad/s] of the end-effector,
//     p_d (3) [m], v_d (3) [m/s] of the elbow
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "agonist/arm/controller.hpp"
#include "mujoco_world.hpp"

namespace {

using agonist::Controller;
using agonist::FicOptions;
using agonist::FrameAxis;
using agonist::FrameTask;
using agonist::NodePtr;
using agonist::ProfileParameters;
using agonist::RobotModel;
using agonist::RobotState;

constexpr char kMagic[8] = {'A', 'G', 'F', '8', 'P', 'L', 'A', 'N'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kEndEffectorAxes = 6;
constexpr std::size_t kElbowAxes = 3;
constexpr Eigen::Index kReferenceColumns = 24;

/// One FIC axis as the Python run built it: its profile F(e) and its options.
struct AxisLaw {
  ProfileParameters profile;
  FicOptions options;
};

struct Law {
  std::string name;
  std::vector<AxisLaw> end_effector;  ///< x, y, z, rx, ry, rz
  std::vector<AxisLaw> elbow;         ///< x, y, z
};

using ReferenceRows = Eigen::Matrix<double, Eigen::Dynamic, kReferenceColumns, Eigen::RowMajor>;

struct Plan {
  Eigen::Index joints = 0;
  Eigen::Index ticks = 0;
  double rate = 0.0;      ///< [Hz]
  double timestep = 0.0;  ///< the physics step [s]
  int steps_per_tick = 0;
  bool robot_gravity_compensation = false;
  bool controller_gravity_compensation = false;
  double viscous_friction = 0.0;  ///< [N m s/rad]
  double coulomb_friction = 0.0;  ///< [N m]
  Eigen::Index first_measured = 0;
  std::string model_path, end_effector_frame, elbow_frame;
  agonist::OrientationError orientation = agonist::OrientationError::rotation_vector;
  Eigen::VectorXd initial_q, lengths, masses;
  std::vector<Law> laws;
  ReferenceRows references;
};

/// Reads the little-endian fields of a plan file in order; a short file throws.
class PlanReader {
 public:
  explicit PlanReader(const std::string& path) : file_(path, std::ios::binary), path_(path) {
    if (!file_) throw std::runtime_error("cannot open the plan file '" + path + "'");
    const std::uint16_t probe = 1;
    unsigned char first = 0;
    std::memcpy(&first, &probe, 1);
    if (first != 1) throw std::runtime_error("07_figure8_replay reads little-endian plan files on little-endian hosts");
  }

  template <typename Value>
  Value read() {
    Value value{};
    bytes(&value, sizeof value);
    return value;
  }
  Eigen::Index count() { return static_cast<Eigen::Index>(read<std::uint64_t>()); }
  std::string text() {
    std::string value(read<std::uint32_t>(), '\0');
    bytes(value.data(), value.size());
    return value;
  }
  Eigen::VectorXd doubles(Eigen::Index size) {
    Eigen::VectorXd values(size);
    bytes(values.data(), static_cast<std::size_t>(size) * sizeof(double));
    return values;
  }
  void bytes(void* out, std::size_t size) {
    file_.read(static_cast<char*>(out), static_cast<std::streamsize>(size));
    if (!file_) throw std::runtime_error("the plan file '" + path_ + "' ends early");
  }
  bool at_end() { return file_.peek() == std::char_traits<char>::eof(); }

 private:
  std::ifstream file_;
  std::string path_;
};

AxisLaw read_axis_law(PlanReader& reader) {
  AxisLaw axis;
  axis.profile.kind = reader.read<std::uint32_t>() == 0 ? agonist::ProfileKind::sigmoid : agonist::ProfileKind::linear;
  axis.profile.stiffness = reader.read<double>();
  axis.profile.linear_limit = reader.read<double>();
  axis.profile.saturation = reader.read<double>();
  axis.profile.max_force = reader.read<double>();
  axis.profile.shape = reader.read<double>();
  axis.options.rule = reader.read<std::uint32_t>() == 0 ? agonist::ConvergenceRule::original
                                                        : agonist::ConvergenceRule::antagonist;
  axis.options.rest_band = reader.read<double>();
  axis.options.rest_phase = reader.read<std::uint32_t>() == 0 ? agonist::RestPhase::diverging
                                                              : agonist::RestPhase::unchanged;
  axis.options.damping = reader.read<double>();
  axis.options.hold_period = reader.read<double>();
  axis.options.delay_ticks = reader.read<double>();
  return axis;
}

Law read_law(PlanReader& reader) {
  Law law;
  law.name = reader.text();
  for (std::size_t i = 0; i < kEndEffectorAxes; ++i) law.end_effector.push_back(read_axis_law(reader));
  for (std::size_t i = 0; i < kElbowAxes; ++i) law.elbow.push_back(read_axis_law(reader));
  return law;
}

Plan read_plan(const std::string& path) {
  PlanReader reader(path);
  char magic[sizeof kMagic];
  reader.bytes(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof magic) != 0) throw std::runtime_error("'" + path + "' is not a plan file");
  if (reader.read<std::uint32_t>() != kVersion) throw std::runtime_error("'" + path + "': unknown plan version");
  Plan plan;
  plan.joints = reader.read<std::uint32_t>();
  plan.ticks = reader.count();
  plan.rate = reader.read<double>();
  plan.timestep = reader.read<double>();
  plan.steps_per_tick = static_cast<int>(reader.read<std::uint32_t>());
  const std::uint32_t flags = reader.read<std::uint32_t>();
  plan.robot_gravity_compensation = (flags & 1U) != 0;
  plan.controller_gravity_compensation = (flags & 2U) != 0;
  plan.viscous_friction = reader.read<double>();
  plan.coulomb_friction = reader.read<double>();
  plan.first_measured = reader.count();
  plan.model_path = reader.text();
  plan.end_effector_frame = reader.text();
  plan.elbow_frame = reader.text();
  plan.orientation = reader.read<std::uint32_t>() == 0 ? agonist::OrientationError::rotation_vector
                                                       : agonist::OrientationError::euler_xyz;
  plan.initial_q = reader.doubles(plan.joints);
  plan.lengths = reader.doubles(plan.joints);
  plan.masses = reader.doubles(plan.joints);
  const std::uint32_t laws = reader.read<std::uint32_t>();
  for (std::uint32_t i = 0; i < laws; ++i) plan.laws.push_back(read_law(reader));
  plan.references.resize(plan.ticks, kReferenceColumns);
  reader.bytes(plan.references.data(), static_cast<std::size_t>(plan.references.size()) * sizeof(double));
  if (!reader.at_end()) throw std::runtime_error("'" + path + "' has bytes after the last reference");
  if (plan.first_measured >= plan.ticks) throw std::runtime_error("'" + path + "': no measured tick");
  return plan;
}

// --- the controller: paper000._controller, with the laws the Python run used -----------------

std::shared_ptr<agonist::FractalImpedanceX> fractal_impedance(const std::vector<AxisLaw>& axes) {
  std::vector<agonist::Profile> profiles;
  std::vector<FicOptions> options;
  for (const AxisLaw& axis : axes) {
    profiles.emplace_back(axis.profile);
    options.push_back(axis.options);
  }
  return std::make_shared<agonist::FractalImpedanceX>(profiles, options);
}

/// The output stage a real 1 kHz interface needs, at the plan's rate, on the arm's actuator
/// limits (|ctrlrange| x |gear| of each joint's motor, as agonist.Robot reads them).
agonist::OutputStageOptions output_stage(const Plan& plan, const examples::World& world) {
  agonist::OutputStageOptions options;
  options.period = 1.0 / plan.rate;
  options.torque_limits = world.torque_limits();
  return options;
}

/// tau = J_ee^T h_ee + J_elbow^T h_elbow (+ g(q) when the plan says so): paper 000 eq. 8, with
/// the output stage after it when one is given.
struct FigureEightController {
  FigureEightController(const Plan& plan, const Law& law, const agonist::OutputStageOptions* stage)
      : model(std::make_shared<RobotModel>(RobotModel::load(plan.model_path).scaled(plan.lengths, plan.masses))),
        end_effector(std::make_shared<FrameTask>(
            *model, plan.end_effector_frame, agonist::TaskLaw(fractal_impedance(law.end_effector)),
            std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z, FrameAxis::rx, FrameAxis::ry,
                                   FrameAxis::rz},
            Eigen::Vector3d::Zero(), plan.orientation, "end_effector")),
        elbow(std::make_shared<FrameTask>(*model, plan.elbow_frame, agonist::TaskLaw(fractal_impedance(law.elbow)),
                                          std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z},
                                          Eigen::Vector3d::Zero(), agonist::OrientationError::rotation_vector,
                                          "elbow")),
        controller(stage ? Controller(model, tree(plan), *stage) : Controller(model, tree(plan))) {}

  NodePtr tree(const Plan& plan) const {
    return std::make_shared<agonist::Superposition>(std::vector<NodePtr>{end_effector, elbow},
                                                    plan.controller_gravity_compensation);
  }

  /// The targets of tick k (the experiment's before_tick).
  void follow(const ReferenceRows& references, Eigen::Index k) {
    const auto row = references.row(k);
    end_effector->set_target_position(row.segment<3>(0).transpose());
    end_effector->set_target_rotation(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(row.data() + 3));
    end_effector->set_target_velocity(row.segment<3>(12).transpose(), row.segment<3>(15).transpose());
    elbow->set_target_position(row.segment<3>(18).transpose());
    elbow->set_target_velocity(row.segment<3>(21).transpose(), Eigen::Vector3d::Zero());
  }

  std::shared_ptr<RobotModel> model;
  std::shared_ptr<FrameTask> end_effector, elbow;
  Controller controller;
};

// --- the loop ------------------------------------------------------------------------------------

struct RunResult {
  Eigen::Vector3d rmse_mm;
  std::vector<double> tick_microseconds;
  agonist::FaultReason fault;
  agonist::OutputStageCounts counts;
};

/// simulate() on the plan with one law: per tick the true state in (a new sequence number each
/// tick), the torque out and held.
RunResult run(const Plan& plan, const Law& law, bool staged) {
  examples::WorldOptions world_options;
  world_options.robot_gravity_compensation = plan.robot_gravity_compensation;
  world_options.viscous_friction = plan.viscous_friction;
  world_options.coulomb_friction = plan.coulomb_friction;
  world_options.timestep = plan.timestep;
  examples::World world(plan.model_path, world_options);
  world.reset(plan.initial_q);
  const agonist::OutputStageOptions options = output_stage(plan, world);
  FigureEightController tree(plan, law, staged ? &options : nullptr);
  RobotState state;
  state.q.resize(plan.joints);
  state.dq.resize(plan.joints);
  RunResult result{Eigen::Vector3d::Zero(), {}, agonist::FaultReason::none, {}};
  result.tick_microseconds.reserve(static_cast<std::size_t>(plan.ticks));
  for (Eigen::Index k = 0; k < plan.ticks; ++k) {
    state.q = world.q();
    state.dq = world.dq();
    if (k >= plan.first_measured) {
      const Eigen::Vector3d error =
          plan.references.row(k).segment<3>(0).transpose() - world.position(plan.end_effector_frame, state.q);
      result.rmse_mm += error.cwiseAbs2();
    }
    tree.follow(plan.references, k);
    state.sequence = static_cast<std::uint64_t>(k) + 1;
    const auto start = std::chrono::steady_clock::now();
    const Eigen::VectorXd& torque = tree.controller.torque(state);
    const auto stop = std::chrono::steady_clock::now();
    result.tick_microseconds.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    world.step(torque, plan.steps_per_tick);
  }
  const double measured = static_cast<double>(plan.ticks - plan.first_measured);
  result.rmse_mm = (result.rmse_mm / measured).cwiseSqrt() * 1e3;
  result.fault = tree.controller.fault();
  if (const agonist::OutputStage* stage = tree.controller.output_stage()) result.counts = stage->counts();
  return result;
}

/// The q-quantile of sorted values (nearest rank).
double quantile(const std::vector<double>& sorted, double q) {
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank > 0 ? rank - 1 : 0)];
}

void print_latency(const std::string& law, const std::vector<double>& sorted) {
  std::printf("latency_us law=%s p50=%.2f p99=%.2f max=%.2f ticks=%zu\n", law.c_str(), quantile(sorted, 0.5),
              quantile(sorted, 0.99), sorted.back(), sorted.size());
}

/// The tick counts in the buckets [0, 1), [1, 2), [2, 4), ... us (empty buckets left out).
void print_histogram(const std::string& law, const std::vector<double>& sorted) {
  std::printf("histogram_us law=%s", law.c_str());
  auto bucket = sorted.begin();
  for (double low = 0.0, high = 1.0; bucket != sorted.end(); low = high, high *= 2.0) {
    const auto next = std::lower_bound(bucket, sorted.end(), high);
    if (next != bucket) std::printf(" %g-%g:%td", low, high, next - bucket);
    bucket = next;
  }
  std::printf("\n");
}

void print_latencies(const std::string& name, const RunResult& result) {
  std::vector<double> latencies = result.tick_microseconds;
  std::sort(latencies.begin(), latencies.end());
  print_latency(name, latencies);
  print_histogram(name, latencies);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s PLAN_FILE (written by 07_figure8_replay.py)\n", argv[0]);
    return 2;
  }
  try {
    const Plan plan = read_plan(argv[1]);
    for (const Law& law : plan.laws) {
      const RunResult result = run(plan, law, false);
      std::printf("rmse_mm law=%s x=%.9f y=%.9f z=%.9f\n", law.name.c_str(), result.rmse_mm.x(), result.rmse_mm.y(),
                  result.rmse_mm.z());
      if (result.fault != agonist::FaultReason::none)
        std::fprintf(stderr, "07_figure8_replay: law %s: the controller latched a fault (%s)\n", law.name.c_str(),
                     agonist::fault_name(result.fault));
      print_latencies(law.name, result);
      const std::string staged_name = law.name + "+stage";
      const RunResult staged = run(plan, law, true);
      std::printf("rmse_staged_mm law=%s x=%.9f y=%.9f z=%.9f\n", staged_name.c_str(), staged.rmse_mm.x(),
                  staged.rmse_mm.y(), staged.rmse_mm.z());
      std::printf("output_stage law=%s saturated=%llu rate_limited=%llu safe_mode=%llu fault=%s\n",
                  staged_name.c_str(), static_cast<unsigned long long>(staged.counts.saturated),
                  static_cast<unsigned long long>(staged.counts.rate_limited),
                  static_cast<unsigned long long>(staged.counts.safe_mode), agonist::fault_name(staged.fault));
      print_latencies(staged_name, staged);
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "07_figure8_replay: %s\n", error.what());
    return 1;
  }
  return 0;
}

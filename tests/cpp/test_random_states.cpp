// A million random and adversarial states through every composition and both core laws on the
// LWR 4+: whatever the state (NaN, Inf, 1e300 rad, 1e306 rad/s, denormals, jumping targets), a
// tick returns a finite torque; a non-finite input latches non_finite_input and a non-finite
// target law_fault; an ordinary state (finite, within about a radian of the posture) latches
// nothing; a healthy superposition's torque is sum_i J_i^T h_i; and no tick allocates.
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agonist/agonist.hpp"
#include "allocation_counter.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::Controller;
using agonist::FaultReason;
using agonist::FicOptions;
using agonist::FrameAxis;
using agonist::FrameTask;
using agonist::NodePtr;
using agonist::Profile;
using agonist::Sigmoid;
using agonist::TaskPtr;
using agonist::Weighting;

constexpr int kStatesPerTree = 125000;

/// Draws states: mostly near the posture, some far, some adversarial in a few entries.
class StateSource {
 public:
  explicit StateSource(const Eigen::VectorXd& q0) : q0_(q0) {}

  /// q, dq into `state`; returns whether every entry is finite. `healthy()` then says whether the
  /// state is also an ordinary one: finite, within about 1 rad and 1 rad/s of the posture at rest.
  bool draw(agonist::RobotState& state) {
    const double scale = pick_scale();
    healthy_ = scale <= 1.0;
    for (Eigen::Index i = 0; i < q0_.size(); ++i) {
      state.q[i] = q0_[i] + scale * normal_(generator_);
      state.dq[i] = scale * normal_(generator_);
    }
    bool finite = true;
    if (uniform_(generator_) < 0.05) finite = corrupt(state.q) && finite;
    if (uniform_(generator_) < 0.05) finite = corrupt(state.dq) && finite;
    healthy_ = healthy_ && finite && state.q.allFinite() && state.dq.allFinite() &&
               (state.q - q0_).cwiseAbs().maxCoeff() < 10.0 && state.dq.cwiseAbs().maxCoeff() < 10.0;
    return finite;
  }

  bool healthy() const { return healthy_; }

  /// A target jump: positions up to 1e3 m away, or (rarely) a NaN entry; returns its finiteness.
  bool target(Eigen::Vector3d& position) {
    position = Eigen::Vector3d::Random() * std::pow(10.0, 6.0 * uniform_(generator_) - 3.0);
    if (uniform_(generator_) < 0.1) {
      position[index(3)] = std::numeric_limits<double>::quiet_NaN();
      return false;
    }
    return true;
  }

  double uniform() { return uniform_(generator_); }

 private:
  double pick_scale() {
    const double u = uniform_(generator_);
    return u < 0.7 ? 0.05 : u < 0.9 ? 1.0 : u < 0.97 ? 1e3 : 1e150;
  }
  Eigen::Index index(Eigen::Index size) {
    return static_cast<Eigen::Index>(uniform_(generator_) * static_cast<double>(size)) % size;
  }
  /// One entry set to an adversarial value; returns whether the vector stays finite.
  bool corrupt(Eigen::VectorXd& values) {
    static const double adversarial[] = {std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::infinity(),
                                         -std::numeric_limits<double>::infinity(),
                                         1e300,
                                         -1e306,
                                         std::numeric_limits<double>::denorm_min(),
                                         std::numeric_limits<double>::max()};
    const double value = adversarial[index(7)];
    values[index(values.size())] = value;
    return std::isfinite(value) && values.allFinite();
  }

  Eigen::VectorXd q0_;
  bool healthy_ = false;
  std::mt19937_64 generator_{20261216};
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

std::shared_ptr<FrameTask> pose_task(const agonist::testing::TreeFixture& f, const FicOptions& options) {
  const Profile translation = Sigmoid(5000, 0.005, 0.006, 150), rotation = Sigmoid(100, 0.057, 0.63, 100);
  auto law = std::make_shared<agonist::FractalImpedance<>>(
      std::vector<Profile>{translation, translation, translation, rotation, rotation, rotation}, options);
  auto task = std::make_shared<FrameTask>(*f.model, "flange", agonist::TaskLaw(law),
                                          std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z,
                                                                 FrameAxis::rx, FrameAxis::ry, FrameAxis::rz});
  task->set_target_position(f.ee->target_position());
  task->set_target_rotation(f.ee->target_rotation());
  return task;
}

TEST(RandomStates, EveryTreeAnswersEveryStateFinitelyWithTheRightReasonAndNoAllocation) {
  agonist::testing::TreeFixture f;
  FicOptions original, held;
  original.rule = agonist::ConvergenceRule::original;
  original.rest_band = 1e-2;
  original.damping = 20.0;
  held.hold_period = 1e-3;
  held.delay_ticks = 1.0;
  held.damping = 20.0;
  const auto ee_original = pose_task(f, original), ee_held = pose_task(f, held);
  const Eigen::MatrixXd stiffness = Eigen::VectorXd::LinSpaced(7, 5.0, 50.0).asDiagonal();
  std::vector<std::pair<const char*, NodePtr>> trees{
      {"superposition", std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow, f.joints})},
      {"superposition, original rule, g(q)",
       std::make_shared<agonist::Superposition>(std::vector<NodePtr>{ee_original, f.elbow}, true)},
      {"superposition, sampled-data hold", std::make_shared<agonist::Superposition>(std::vector<NodePtr>{ee_held, f.elbow})},
      {"hierarchy",
       std::make_shared<agonist::Hierarchy>(std::vector<std::vector<TaskPtr>>{{f.elbow}},
                                            std::vector<NodePtr>{f.ee, f.joints}, Weighting::mass)}};
  for (Weighting weighting : {Weighting::none, Weighting::identity, Weighting::mass, Weighting::matrix})
    trees.emplace_back("projection", std::make_shared<agonist::NullspaceProjection>(
                                         std::vector<TaskPtr>{f.ee}, std::vector<NodePtr>{f.elbow, f.joints},
                                         weighting, weighting == Weighting::matrix ? stiffness : Eigen::MatrixXd()));
  StateSource source(f.q0);
  agonist::RobotState state = f.state(f.q0, Eigen::VectorXd::Zero(7));
  const Eigen::Vector3d elbow_target = f.elbow->target_position();
  Eigen::Vector3d target;
  long states = 0, unexpected_reasons = 0, identity_failures = 0, faults = 0, allocations = 0, healthy = 0,
       healthy_faults = 0;
  Eigen::VectorXd sum(7);
  for (auto& [name, root] : trees) {
    Controller controller(f.model, root);
    const bool checks_identity = std::string(name) == "superposition";
    for (int k = 0; k < kStatesPerTree; ++k, ++states) {
      bool target_finite = true;
      if (source.uniform() < 0.02) {
        target_finite = source.target(target);
        f.elbow->set_target_position(target);
      }
      const bool input_finite = source.draw(state);
      const long allocations_before = agonist::testing::heap_allocations();
      const Eigen::VectorXd& torque = controller.torque(state);
      allocations += agonist::testing::heap_allocations() - allocations_before;
      ASSERT_TRUE(torque.allFinite()) << name << " state " << k;
      const FaultReason reason = controller.fault();
      faults += reason != FaultReason::none;
      if (source.healthy() && target_finite) {
        ++healthy;
        healthy_faults += reason != FaultReason::none;
      }
      if (!input_finite && reason != FaultReason::non_finite_input) ++unexpected_reasons;
      if (input_finite && !target_finite && reason != FaultReason::law_fault && root->fault() != FaultReason::law_fault)
        ++unexpected_reasons;
      if (reason == FaultReason::none && k % 97 == 0 && checks_identity) {
        sum.noalias() = f.ee->jacobian().transpose() * f.ee_law->force();
        sum.noalias() += f.elbow->jacobian().transpose() * f.elbow_law->force();
        sum.noalias() += f.joints->jacobian().transpose() * f.joint_law->force();
        identity_failures += !(sum - torque).isZero(1e-9 * (1.0 + torque.cwiseAbs().maxCoeff()));
      }
      if (reason != FaultReason::none || !target_finite) {
        f.elbow->set_target_position(elbow_target);
        const long before_reset = agonist::testing::heap_allocations();
        controller.reset();
        allocations += agonist::testing::heap_allocations() - before_reset;
      }
    }
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(unexpected_reasons, 0);
  EXPECT_EQ(identity_failures, 0);
  EXPECT_GE(states, 1000000);
  EXPECT_GT(faults, states / 100) << "the adversarial states reached the fault paths";
  EXPECT_EQ(healthy_faults, 0) << "of " << healthy << " ordinary states, some latched a fault";
  EXPECT_GT(healthy, states / 2) << "most states are ordinary ones";
}

}  // namespace

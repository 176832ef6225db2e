// The reference governor (docs/theory.md, "The reference governor") and the prediction of a lost
// state (docs/theory.md, "Dropped packets"): a feasible moving target passes bit for bit, a jump
// is released at its stated speed and arrives, a reset re-seeds from the measured pose; with the
// governor off or never binding the tree's torques are those without one; a repeated state
// sequence is replaced by q + dq T per missed tick and the watchdog still counts it.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>

#include "test_support.hpp"
#include "tree_fixture.hpp"

#include "agonist/governor.hpp"

namespace {

using agonist::Controller;
using agonist::NodePtr;
using agonist::OutputStageOptions;
using agonist::ReferenceGovernor;
using agonist::testing::TreeFixture;
using agonist_test::kInf;

TEST(Governor, AFeasibleMovingTargetPassesBitForBit) {
  const double period = 1e-3;
  ReferenceGovernor<3> governor(period, Eigen::Vector3d::Constant(0.05));
  for (int k = 0; k < 4000; ++k) {
    const double t = k * period;
    const Eigen::Vector3d target(0.6, 0.1 * std::sin(M_PI * t), 0.5 + 0.2 * std::sin(0.5 * M_PI * t));
    const Eigen::Vector3d velocity(0.0, 0.1 * M_PI * std::cos(M_PI * t), 0.1 * M_PI * std::cos(0.5 * M_PI * t));
    const Eigen::Vector3d& governed = governor.update(target, velocity, target);
    ASSERT_FALSE(governor.active()) << "tick " << k;
    ASSERT_TRUE((governed.array() == target.array()).all());
    ASSERT_TRUE((governor.velocity().array() == velocity.array()).all());
  }
}

TEST(Governor, AJumpIsReleasedAtItsSpeedAndArrives) {
  const double period = 1e-3, speed = 0.1;
  ReferenceGovernor<> governor(period, Eigen::VectorXd::Constant(2, speed));
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(2), zero = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd target = (Eigen::VectorXd(2) << 0.3, -0.05).finished();
  governor.update(start, zero, start);
  Eigen::VectorXd previous = governor.governed();
  int ticks = 0;
  while ((governor.governed().array() != target.array()).any() && ticks < 100000) {
    governor.update(target, zero, start);
    const Eigen::VectorXd step = governor.governed() - previous;
    ASSERT_LE(step.cwiseAbs().maxCoeff(), speed * period * (1 + 1e-12));
    previous = governor.governed();
    ++ticks;
  }
  // 0.3 m in steps of v_gov T, and at most one more tick for the rounding of their sum
  EXPECT_NEAR(ticks, std::ceil(0.3 / (speed * period) - 1e-9), 1.0);
  EXPECT_FALSE(governor.active());
  governor.reset();
  const Eigen::VectorXd measured = (Eigen::VectorXd(2) << -0.2, 0.1).finished();
  governor.update(target, zero, measured);
  EXPECT_LE((governor.governed() - measured).cwiseAbs().maxCoeff(), speed * period * (1 + 1e-12))
      << "after a reset the governor starts from the measured value";
}

TEST(Governor, BadSettingsNameTheField) {
  agonist_test::expect_config_error([] { ReferenceGovernor<>(0.0, Eigen::VectorXd::Ones(2)); }, "period");
  agonist_test::expect_config_error([] { ReferenceGovernor<>(1e-3, Eigen::VectorXd::Constant(2, -1.0)); },
                                    "release_speed[0]");
  TreeFixture f;
  agonist_test::expect_config_error([&] { f.ee->set_governor(1e-3, Eigen::VectorXd::Ones(3)); },
                                    "release_speed (v_gov) [m/s or rad/s] must have 6 entries");
}

/// Random states around q0 for the tree tests.
Eigen::VectorXd around(const Eigen::VectorXd& q, double scale, unsigned seed) {
  std::srand(seed);
  return q + scale * Eigen::VectorXd::Random(q.size());
}

TEST(Governor, ATreeWhoseGovernorNeverBindsGivesTheSameTorquesBitForBit) {
  TreeFixture plain, governed;
  governed.ee->set_governor(1e-3, Eigen::VectorXd::Constant(6, 1e6));
  governed.elbow->set_governor(1e-3, Eigen::VectorXd::Constant(3, kInf));
  governed.joints->set_governor(1e-3, Eigen::VectorXd::Constant(7, 1e6));
  Controller a(plain.model, std::make_shared<agonist::Superposition>(std::vector<NodePtr>{plain.ee, plain.elbow, plain.joints}));
  Controller b(governed.model,
               std::make_shared<agonist::Superposition>(std::vector<NodePtr>{governed.ee, governed.elbow, governed.joints}));
  for (unsigned k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = around(plain.q0, 0.02, k), dq = around(Eigen::VectorXd::Zero(7), 0.2, k + 7);
    const Eigen::VectorXd tau_a = a.torque(plain.state(q, dq));
    const Eigen::VectorXd tau_b = b.torque(governed.state(q, dq));
    ASSERT_TRUE((tau_a.array() == tau_b.array()).all()) << "tick " << k;
  }
}

TEST(Governor, AFrameTargetStepReachesTheLawAtTheReleaseSpeed) {
  TreeFixture f;
  const double period = 1e-3, speed = 0.1, angular = 0.5;
  Eigen::VectorXd speeds(6);
  speeds << speed, speed, speed, angular, angular, angular;
  f.ee->set_governor(period, speeds);
  Controller controller(f.model, f.ee);
  const Eigen::VectorXd dq = Eigen::VectorXd::Zero(7);
  controller.torque(f.state(f.q0, dq));
  const Eigen::Vector3d start = f.ee->governed_position();
  const Eigen::Matrix3d start_rotation = f.ee->governed_rotation();
  f.ee->set_target_position(f.ee->target_position() + Eigen::Vector3d(0.0, 0.3, 0.0));
  f.ee->set_target_rotation(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix() * f.ee->target_rotation());
  Eigen::Vector3d previous = start;
  Eigen::Matrix3d previous_rotation = start_rotation;
  int ticks = 0;
  while (f.ee->governor_active() || ticks == 0) {
    controller.torque(f.state(f.q0, dq));  // the arm held still: only the target moves
    ASSERT_LE((f.ee->governed_position() - previous).cwiseAbs().maxCoeff(), speed * period * (1 + 1e-9));
    ASSERT_LE(agonist::rotation_log(f.ee->governed_rotation() * previous_rotation.transpose()).cwiseAbs().maxCoeff(),
              angular * period * (1 + 1e-9));
    previous = f.ee->governed_position();
    previous_rotation = f.ee->governed_rotation();
    ASSERT_LT(++ticks, 10000);
  }
  EXPECT_NEAR(ticks, std::ceil(0.3 / (speed * period) - 1e-9), 1.0);
  EXPECT_TRUE((f.ee->governed_position().array() == f.ee->target_position().array()).all());
  EXPECT_TRUE((f.ee->governed_rotation().array() == f.ee->target_rotation().array()).all());
  controller.reset();
  controller.torque(f.state(f.q0, dq));
  EXPECT_LE((f.ee->governed_position() - start).cwiseAbs().maxCoeff(), speed * period * (1 + 1e-9))
      << "a reset re-seeds the governor from the measured pose";
}

OutputStageOptions stage_options() {
  OutputStageOptions options;
  options.period = 1e-3;
  options.torque_limits = Eigen::VectorXd::Constant(7, 200.0);
  options.soft_start = false;
  return options;
}

TEST(PredictedState, ARepeatedSequenceIsPredictedFromTheLastFreshState) {
  TreeFixture predicting, fed;
  Controller a(predicting.model, predicting.ee, stage_options());
  Controller b(fed.model, fed.ee, stage_options(), false);
  const Eigen::VectorXd q = around(predicting.q0, 0.02, 1), dq = around(Eigen::VectorXd::Zero(7), 0.5, 2);
  agonist::RobotState fresh = predicting.state(q, dq);
  fresh.sequence = 1;
  a.torque(fresh);
  b.torque(fresh);
  for (int missed = 1; missed <= 3; ++missed) {
    const Eigen::VectorXd tau = a.torque(fresh);  // the same packet again: lost
    agonist::RobotState expected = fed.state(q + (missed * 1e-3) * dq, dq);
    expected.sequence = 1 + static_cast<std::uint64_t>(missed);
    const Eigen::VectorXd reference = b.torque(expected);
    ASSERT_LT((tau - reference).cwiseAbs().maxCoeff(), 1e-12) << "missed " << missed;
    const auto& layout = a.telemetry_layout();
    const auto slot = std::find_if(layout.begin(), layout.end(), [](const auto& s) { return s.name == "output.predicted_state"; });
    ASSERT_NE(slot, layout.end());
    EXPECT_EQ(a.telemetry()[slot->offset], 1.0);
  }
  EXPECT_EQ(a.output_stage()->counts().repeated_state, 3u) << "the watchdog still counts the repeats";
}

}  // namespace

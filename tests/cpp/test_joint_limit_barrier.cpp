// The joint-limit barrier on the LWR 4+ model: zero away from the limits, a push away from a
// limit within the margin, V the integral of its spring torque, and a damper that only takes
// energy out.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agonist/arm/controller.hpp"
#include "agonist/arm/joint_limit_barrier.hpp"
#include "test_support.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::JointLimitBarrier;
using agonist::RobotModel;
using Eigen::VectorXd;

class Barrier : public ::testing::Test {
 protected:
  std::shared_ptr<RobotModel> model =
      std::make_shared<RobotModel>(RobotModel::load(agonist_test::models_dir() + "/kuka_lwr4.xml"));
  VectorXd torque_limits = agonist::testing::lwr4_torque_limits();
  double margin = 0.1;
  JointLimitBarrier barrier{*model, margin, JointLimitBarrier::default_stiffness(torque_limits, margin)};
  VectorXd lower = model->lower_limits(), upper = model->upper_limits();
  VectorXd mid = 0.5 * (lower + upper);

  const VectorXd& torque_at(const VectorXd& q, const VectorXd& dq) {
    model->update(q, dq);
    barrier.update(agonist::TickContext{*model});
    return barrier.torque();
  }
  double energy_at(const VectorXd& q) {
    torque_at(q, VectorXd::Zero(7));
    return barrier.stored_energy();
  }
};

TEST_F(Barrier, ZeroAwayFromTheLimits) {
  const VectorXd q0 = agonist::testing::TreeFixture().q0;
  for (const VectorXd& q : {mid, q0, VectorXd(lower.array() + 1.01 * margin), VectorXd(upper.array() - 1.01 * margin)}) {
    EXPECT_TRUE(torque_at(q, VectorXd::Constant(7, 0.3)).isZero());
    EXPECT_EQ(barrier.stored_energy(), 0.0);
  }
}

TEST_F(Barrier, PushesAwayFromTheNearerLimitOnlyOnItsJoint) {
  for (Eigen::Index i = 0; i < 7; ++i) {
    for (const double depth : {0.01, 0.05, 0.1, 0.15}) {  // 0.1: at the limit; 0.15: beyond it
      VectorXd q = mid;
      q[i] = lower[i] + margin - depth;
      const VectorXd near_lower = torque_at(q, VectorXd::Zero(7));
      q[i] = upper[i] - margin + depth;
      const VectorXd near_upper = torque_at(q, VectorXd::Zero(7));
      EXPECT_GT(near_lower[i], 0.0) << i;
      EXPECT_LT(near_upper[i], 0.0) << i;
      EXPECT_NEAR(near_lower[i], barrier.stiffness()[i] * depth, 1e-9);
      EXPECT_EQ(near_lower.norm(), std::abs(near_lower[i])) << "only joint " << i;
    }
    VectorXd q = mid;
    q[i] = lower[i];
    EXPECT_NEAR(torque_at(q, VectorXd::Zero(7))[i], JointLimitBarrier::kLimitTorqueFraction * torque_limits[i], 1e-9)
        << "20 % of the torque limit at the limit";
  }
}

TEST_F(Barrier, EnergyIsTheIntegralOfTheTorque) {
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < 7; ++i) {
    for (const double depth : {0.003, 0.04, 0.099, 0.12}) {
      for (const bool at_lower : {true, false}) {
        VectorXd q = mid;
        q[i] = at_lower ? lower[i] + margin - depth : upper[i] - margin + depth;
        const double tau = torque_at(q, VectorXd::Zero(7))[i];
        VectorXd plus = q, minus = q;
        plus[i] += h;
        minus[i] -= h;
        const double slope = (energy_at(plus) - energy_at(minus)) / (2.0 * h);
        EXPECT_NEAR(tau, -slope, 1e-6 * (1.0 + std::abs(tau))) << "joint " << i << " depth " << depth;
      }
    }
  }
}

TEST_F(Barrier, TheDamperOnlyTakesEnergyOut) {
  // tau . dq + dV/dt = -b s dq^2 <= 0 at any state (dV/dt by a central difference along dq).
  const double h = 1e-7;
  for (const double speed : {-2.0, -0.3, 0.0, 0.4, 3.0}) {
    for (const double depth : {0.02, 0.08, 0.11}) {
      VectorXd q = mid, dq = VectorXd::Zero(7);
      q[3] = lower[3] + margin - depth;
      dq[3] = speed;
      q[5] = upper[5] - margin + 0.5 * depth;
      dq[5] = -speed;
      const double power = torque_at(q, dq).dot(dq);
      const double rate = (energy_at(q + h * dq) - energy_at(q - h * dq)) / (2.0 * h);
      EXPECT_LE(power + rate, 1e-6) << speed << " " << depth;
      if (speed != 0.0) {
        EXPECT_LT(power + rate, 0.0) << "damping inside the margin";
      }
    }
  }
}

TEST_F(Barrier, IsATaskAnyCompositionTakes) {
  agonist::testing::TreeFixture f;
  auto barrier_task = std::make_shared<JointLimitBarrier>(*f.model, margin,
                                                          JointLimitBarrier::default_stiffness(torque_limits, margin));
  agonist::Controller superposition(
      f.model, std::make_shared<agonist::Superposition>(std::vector<agonist::NodePtr>{f.ee, barrier_task}, true));
  agonist::Controller projection(f.model, std::make_shared<agonist::NullspaceProjection>(
                                              std::vector<agonist::TaskPtr>{f.ee}, std::vector<agonist::NodePtr>{barrier_task},
                                              agonist::Weighting::identity));
  VectorXd q = f.q0;
  q[3] = f.model->lower_limits()[3] + 0.5 * margin;
  for (agonist::Controller* controller : {&superposition, &projection}) {
    EXPECT_TRUE(controller->torque(f.state(q, VectorXd::Zero(7))).allFinite());
    EXPECT_EQ(controller->fault(), agonist::FaultReason::none);
    EXPECT_GT(barrier_task->stored_energy(), 0.0);
    bool found = false;
    for (const agonist::TelemetrySlot& slot : controller->telemetry_layout()) found = found || slot.name == "task.joint_limits.energy";
    EXPECT_TRUE(found);
  }
}

TEST_F(Barrier, RefusesBadParametersNamingTheField) {
  using agonist_test::expect_config_error;
  const VectorXd k = VectorXd::Constant(7, 100.0);
  expect_config_error([&] { JointLimitBarrier b(*model, -0.1, k); }, "margin [rad] must be finite and > 0, got -0.1");
  expect_config_error([&] { JointLimitBarrier b(*model, 3.0, k); }, "at most half of joint 0's range");
  expect_config_error([&] { JointLimitBarrier b(*model, 0.1, VectorXd::Ones(3)); }, "stiffness [N m/rad] must have 7");
  expect_config_error([&] { JointLimitBarrier b(*model, 0.1, -k); }, "stiffness[0] [N m/rad]");
  expect_config_error([&] { JointLimitBarrier b(*model, 0.1, k, VectorXd::Constant(7, std::nan(""))); }, "damping[0]");
}

}  // namespace

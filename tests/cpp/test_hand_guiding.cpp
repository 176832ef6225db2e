// Hand guiding (include/agonist/admittance.hpp, include/agonist/arm/force_observer.hpp): the
// admittance's storage never exceeds the work done on it, its deadband's hysteresis, speed cap
// and offset bound; the momentum observer recovers a known external wrench on the LWR 4+ when the
// arm is moved by the model's own forward dynamics, after zeroing an unknown joint-torque bias;
// the frame task adds the offset to its target; bad input is named.
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "agonist/admittance.hpp"
#include "agonist/arm/controller.hpp"
#include "test_support.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::Admittance;
using agonist::AdmittanceOptions;
using Eigen::Vector3d;
using Eigen::VectorXd;

TEST(Admittance, StoresNoMoreThanTheWorkDoneOnIt) {
  std::mt19937 rng(7);
  std::normal_distribution<double> force(0.0, 30.0);
  for (double stiffness : {0.0, 50.0, 400.0}) {
    AdmittanceOptions options;
    options.stiffness = stiffness;
    options.max_offset = 0.05;  // small, so that the bound acts
    Admittance admittance(options);
    double worst = -1.0;
    for (int k = 0; k < 20000; ++k) {
      const Vector3d f(force(rng), force(rng), force(rng));
      admittance.update(k % 3000 < 1500 ? f : Vector3d(f * 0.05));
      worst = std::max(worst, admittance.stored_energy() - admittance.input_work());
      EXPECT_LE(admittance.velocity().norm(), options.max_speed * (1 + 1e-12));
      EXPECT_LE(admittance.offset().norm(), options.max_offset * (1 + 1e-12));
    }
    EXPECT_LE(worst, 1e-12) << "stiffness " << stiffness;
  }
}

TEST(Admittance, TheDeadbandHasHysteresisAndStops) {
  AdmittanceOptions options;
  Admittance admittance(options);
  const Vector3d direction = Vector3d(1, 2, -2).normalized();
  for (int k = 0; k < 500; ++k) admittance.update(direction * options.engage_force);  // at F_on: not yet
  EXPECT_FALSE(admittance.engaged());
  EXPECT_EQ(admittance.offset().norm(), 0.0);
  admittance.update(direction * (options.engage_force * 1.01));
  EXPECT_TRUE(admittance.engaged());
  const double between = 0.5 * (options.engage_force + options.release_force);
  for (int k = 0; k < 2000; ++k) admittance.update(direction * between);  // between F_off and F_on: still guided
  EXPECT_TRUE(admittance.engaged());
  // held, the target moves at (F - F_off) / D_a along the force
  EXPECT_NEAR(admittance.velocity().dot(direction), (between - options.release_force) / options.damping, 1e-9);
  EXPECT_NEAR(admittance.velocity().cross(direction).norm(), 0.0, 1e-12);
  admittance.update(direction * (options.release_force * 0.99));
  EXPECT_FALSE(admittance.engaged());
  const Vector3d stayed = admittance.offset();
  for (int k = 0; k < 2000; ++k) admittance.update(Vector3d::Zero());
  EXPECT_LT(admittance.velocity().norm(), 1e-12) << "push and stay: the damper stops it";
  EXPECT_LT((admittance.offset() - stayed).norm(), 1e-3);
}

TEST(Admittance, SpringsBackWithStiffness) {
  AdmittanceOptions options;
  options.stiffness = 100.0;
  Admittance admittance(options);
  for (int k = 0; k < 1000; ++k) admittance.update(Vector3d(20.0, 0.0, 0.0));
  EXPECT_GT(admittance.offset().x(), 0.1);
  for (int k = 0; k < 20000; ++k) admittance.update(Vector3d::Zero());
  EXPECT_LT(admittance.offset().norm(), 1e-6);
}

TEST(Admittance, BadOptionsAreNamed) {
  AdmittanceOptions options;
  options.release_force = 8.0;  // above F_on
  agonist_test::expect_config_error([&] { Admittance a(options); }, "engage_force (F_on)");
  options = AdmittanceOptions{};
  options.stiffness = 1e6;  // D_a < K_a T / 2: not passive
  agonist_test::expect_config_error([&] { Admittance a(options); }, "damping (D_a)");
  options = AdmittanceOptions{};
  options.mass = std::nan("");
  agonist_test::expect_config_error([&] { Admittance a(options); }, "mass (M_a)");
}

/// The LWR 4+ moved by the model's own forward dynamics under a PD about q0 plus g(q), an
/// unknown constant joint-torque bias, and from `push_at` on a constant wrench at the flange; the
/// observer sees the commands (without the bias) and the state once per period.
struct ObservedArm {
  agonist::testing::TreeFixture f;
  agonist::ForceObserverOptions options;
  double period = 1e-3;
  int substeps = 10;

  Eigen::Matrix<double, 6, 1> run(const Eigen::Matrix<double, 6, 1>& wrench, const VectorXd& bias, double push_at,
                                  double duration) {
    options.period = period;
    options.interface_compensates_gravity = false;
    agonist::RobotModel& model = *f.model;
    const Eigen::Index flange = model.frame_id("flange");
    agonist::ForceObserver observer(model, flange, Vector3d::Zero(), options);
    VectorXd q = f.q0, dq = VectorXd::Zero(7), command(7);
    agonist::RobotModel::Matrix6X jacobian(6, 7);
    const int ticks = static_cast<int>(std::round(duration / period));
    for (int k = 0; k < ticks; ++k) {
      model.update(q, dq);
      // a PD through M(q) (15 rad/s, damping ratio 0.7: after a push it settles within 0.4 s, so
      // the estimate is judged where tau_ext = J(q)^T F changes slower than its lag) with a
      // wobble of 5 rad/s^2 at 4 rad/s that keeps the arm moving, so that C(q, dq) and dM/dt act
      const VectorXd pd = 225.0 * (f.q0 - q) - 21.0 * dq + VectorXd::Constant(7, 5.0 * std::sin(4.0 * k * period));
      command = model.gravity() + model.mass_matrix() * pd;
      observer.update(model, command);  // the torque applied over the coming period is this tick's command
      for (int s = 0; s < substeps; ++s) {
        const double time = (k + static_cast<double>(s) / substeps) * period;
        if (s > 0) model.update(q, dq);
        model.frame_jacobian(flange, Vector3d::Zero(), jacobian);
        VectorXd external = bias;
        if (time >= push_at) external += jacobian.transpose() * wrench;
        const VectorXd acceleration =
            model.mass_matrix().llt().solve(command + external - model.nonlinear_effects());
        dq += (period / substeps) * acceleration;
        q += (period / substeps) * dq;
      }
    }
    model.update(q, dq);
    return observer.wrench();
  }
};

TEST(ForceObserver, RecoversAnExternalWrenchAfterZeroingTheBias) {
  ObservedArm arm;
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << 15.0, -8.0, 20.0, 0.0, 0.0, 0.0;
  VectorXd bias(7);
  bias << 1.5, -2.0, 0.8, 1.0, -0.3, 0.2, 0.1;
  const Eigen::Matrix<double, 6, 1> before = arm.run(wrench, bias, 10.0, 0.6);  // no push yet: the bias is zeroed
  EXPECT_LT(before.head<3>().norm(), 0.3) << before.transpose();
  const Eigen::Matrix<double, 6, 1> after = arm.run(wrench, bias, 0.6, 1.2);  // 15 time constants after the push
  EXPECT_LT((after.head<3>() - wrench.head<3>()).norm(), 0.02 * wrench.head<3>().norm()) << after.transpose();
  agonist::ForceObserverOptions early;
  early.bias_time = 0.1;  // the estimate has not settled by then (6 / 40 s)
  agonist_test::expect_config_error(
      [&] { agonist::ForceObserver(*arm.f.model, arm.f.model->frame_id("flange"), Vector3d::Zero(), early); },
      "bias_time [s]");
}

TEST(ForceObserver, FollowsAStepWithItsTimeConstant) {
  ObservedArm arm;
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << 0.0, 30.0, 0.0, 0.0, 0.0, 0.0;
  const VectorXd bias = VectorXd::Zero(7);
  const double tau = 1.0 / arm.options.gain;  // one time constant after the step: 1 - 1/e of it
  const double reached = arm.run(wrench, bias, 0.5, 0.5 + tau)[1] / wrench[1];
  EXPECT_NEAR(reached, 1.0 - std::exp(-1.0), 0.05);
}

TEST(HandGuiding, TheFrameTaskAddsTheOffsetAndItsStorage) {
  agonist::testing::TreeFixture f;
  const Vector3d target = f.ee->target_position();
  f.ee->set_admittance(AdmittanceOptions{});
  agonist::Controller controller(f.model, f.ee);
  const agonist::RobotState state = f.state(f.q0, VectorXd::Zero(7));
  for (int k = 0; k < 300; ++k) {
    f.ee->set_interaction_force(Vector3d(0.0, 12.0, 0.0));
    controller.torque(state);
  }
  const Vector3d offset = f.ee->admittance()->offset();
  EXPECT_GT(offset.y(), 0.0);
  EXPECT_NEAR(offset.x(), 0.0, 1e-15);
  EXPECT_TRUE(f.ee->governed_position().isApprox(target + offset, 1e-15)) << "the law sees the moved target";
  EXPECT_NEAR(f.ee->stored_energy(), f.ee->law().stored_energy() + f.ee->admittance()->stored_energy(), 1e-15);
  controller.reset();
  EXPECT_EQ(f.ee->admittance()->offset().norm(), 0.0);
  agonist::testing::TreeFixture rotation_only;
  auto law = std::make_shared<agonist::FractalImpedance<>>(
      std::vector<agonist::Profile>(3, agonist::Sigmoid(100, 0.05, 0.6, 50)));
  agonist::FrameTask orientation(*rotation_only.model, "flange", agonist::TaskLaw(law),
                                 {agonist::FrameAxis::rx, agonist::FrameAxis::ry, agonist::FrameAxis::rz});
  agonist_test::expect_config_error([&] { orientation.set_admittance(AdmittanceOptions{}); }, "position axis");
  agonist_test::expect_config_error([&] { controller.set_force_observer(rotation_only.elbow); }, "admittance");
}

TEST(HandGuiding, AFirstAdmittanceAfterTheControllerLaidOutTheTelemetryIsRefused) {
  agonist::testing::TreeFixture f;
  agonist::Controller controller(f.model, f.ee);
  const auto size = controller.telemetry().size();
  agonist_test::expect_config_error([&] { f.ee->set_admittance(AdmittanceOptions{}); }, "before the Controller");
  EXPECT_EQ(f.ee->admittance(), nullptr);
  agonist::testing::TreeFixture g;
  g.ee->set_admittance(AdmittanceOptions{});
  agonist::Controller guided(g.model, g.ee);
  AdmittanceOptions softer;
  softer.damping = 120.0;
  g.ee->set_admittance(softer);  // the same telemetry blocks: a new admittance may replace the old
  EXPECT_EQ(g.ee->admittance()->options().damping, 120.0);
  EXPECT_GT(guided.telemetry().size(), size) << "the admittance's blocks are in the controller's telemetry";
}

}  // namespace

// The postural optimisation's inner loop (include/agonist/planning/posture.hpp): Jlog against finite
// differences of the rotation log, A = -de/dq against finite differences of the pose error, the
// step solves its normal equations and pulls only in the nullspace, iterations reach reachable
// targets inside the bounds, a track stops at an unreachable sample, and the frame references
// are the model's forward kinematics.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agonist/planning/posture.hpp"
#include "source_paths.hpp"
#include "test_support.hpp"

namespace {

using agonist::Matrix3d;
using agonist::PostureSettings;
using agonist::PostureSolver;
using agonist::RobotModel;
using agonist::RowMajorMatrix;
using agonist::Vector3d;
using Eigen::VectorXd;

Matrix3d exp_so3(const Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

RobotModel lwr4() { return RobotModel::load(agonist_test::models_dir() + "/kuka_lwr4.xml"); }

PostureSettings settings_for(const RobotModel& model, bool orientation = true,
                             const Vector3d& offset = Vector3d::Zero()) {
  PostureSettings settings;
  settings.frame = model.frame_id("flange");
  settings.offset = offset;
  settings.orientation = orientation;
  settings.posture_weights = VectorXd::LinSpaced(model.nv(), static_cast<double>(model.nv()), 1.0);
  settings.lower = model.lower_limits().array() + 0.02;
  settings.upper = model.upper_limits().array() - 0.02;
  return settings;
}

VectorXd random_configuration(std::mt19937& rng, const PostureSettings& settings, double fraction = 0.8) {
  std::uniform_real_distribution<double> uniform(-fraction, fraction);
  VectorXd q(settings.lower.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double middle = 0.5 * (settings.lower[i] + settings.upper[i]);
    q[i] = middle + uniform(rng) * 0.5 * (settings.upper[i] - settings.lower[i]);
  }
  return q;
}

TEST(Posture, RotationLogJacobianIsTheDerivativeOfTheLog) {
  std::mt19937 rng(2);
  std::normal_distribution<double> normal;
  const double step = 1e-6;
  for (const double angle : {1e-7, 1e-4, 5e-3, 0.01, 0.02, 0.5, 2.0, 3.0}) {
    const Vector3d log = angle * Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const Matrix3d rotation = exp_so3(log);
    const Matrix3d jacobian = agonist::rotation_log_jacobian(log);
    Matrix3d differences;
    for (int j = 0; j < 3; ++j) {
      const Vector3d d = step * Vector3d::Unit(j);
      differences.col(j) = (agonist::rotation_log(rotation * exp_so3(d)) - agonist::rotation_log(rotation * exp_so3(-d))) /
                           (2.0 * step);
    }
    EXPECT_LT((jacobian - differences).cwiseAbs().maxCoeff(), 1e-7) << "angle " << angle;
  }
  EXPECT_LT((agonist::rotation_log_jacobian(Vector3d::Zero()) - Matrix3d::Identity()).norm(), 1e-15);
}

TEST(Posture, ResidualJacobianIsMinusTheDerivativeOfThePoseError) {
  const RobotModel model = lwr4();
  std::mt19937 rng(4);
  for (const bool orientation : {true, false}) {
    PostureSolver solver(model, settings_for(model, orientation, Vector3d(0.01, -0.02, 0.1)));
    for (int trial = 0; trial < 10; ++trial) {
      const VectorXd q = random_configuration(rng, solver.settings());
      const Vector3d position(0.5, 0.1, 0.4);
      const Matrix3d rotation = exp_so3(Vector3d(0.3, -1.0, 2.0));
      const Eigen::MatrixXd jacobian = solver.evaluate(q, position, rotation).jacobian;
      ASSERT_EQ(jacobian.rows(), solver.rows());
      const double step = 1e-6;
      for (Eigen::Index j = 0; j < q.size(); ++j) {
        VectorXd plus = q, minus = q;
        plus[j] += step;
        minus[j] -= step;
        const VectorXd after = solver.evaluate(plus, position, rotation).error;
        const VectorXd before = solver.evaluate(minus, position, rotation).error;
        EXPECT_LT((-(after - before) / (2.0 * step) - jacobian.col(j)).cwiseAbs().maxCoeff(), 1e-6);
      }
      const auto& residual = solver.evaluate(q, position, rotation);
      EXPECT_NEAR(residual.position_error, residual.error.head<3>().norm(), 1e-15);
      EXPECT_NEAR(residual.orientation_error, orientation ? residual.error.tail<3>().norm() : 0.0, 1e-15);
    }
  }
}

TEST(Posture, StepSolvesTheNormalEquationsAndPullsOnlyInTheNullspace) {
  const RobotModel model = lwr4();
  PostureSettings settings = settings_for(model);
  settings.max_step = 1e3;  // no scaling: the step is the solution of the normal equations
  PostureSolver solver(model, settings);
  std::mt19937 rng(6);
  const Vector3d position(0.55, 0.05, 0.5);
  const Matrix3d rotation = exp_so3(Vector3d(0.0, 2.8, 0.0));
  for (int trial = 0; trial < 20; ++trial) {
    VectorXd q = random_configuration(rng, settings);
    if (trial % 2) q[3] = settings.upper[3] - 0.01;  // joint 4 inside its limit band
    const auto residual = solver.evaluate(q, position, rotation);
    const Eigen::MatrixXd& A = residual.jacobian;
    VectorXd plain(q.size()), pulled(q.size());
    solver.step(q, residual, q, 0.0, plain);
    const VectorXd nominal = random_configuration(rng, settings);
    solver.step(q, residual, nominal, 0.5, pulled);
    const VectorXd dq = plain - q;
    const double above = q[3] - (settings.upper[3] - settings.limit_band);
    VectorXd active = VectorXd::Zero(q.size()), limit_residual = VectorXd::Zero(q.size());
    if (above > 0.0) {
      active[3] = 1.0;
      limit_residual[3] = above;
    }
    Eigen::MatrixXd hessian = settings.pose_weight * A.transpose() * A;
    hessian.diagonal() += settings.limit_weight * active + settings.posture_weights +
                          VectorXd::Constant(q.size(), settings.regularisation);
    const VectorXd gradient = settings.pose_weight * A.transpose() * residual.error -
                              settings.limit_weight * active.cwiseProduct(limit_residual);
    const auto at_a_bound = [&](const VectorXd& x) {
      return (x.array() <= settings.lower.array()).any() || (x.array() >= settings.upper.array()).any();
    };
    if (at_a_bound(plain) || at_a_bound(pulled)) continue;
    EXPECT_LT((hessian * dq - gradient).norm(), 1e-8 * gradient.norm());
    const VectorXd pull = pulled - plain;
    EXPECT_LT((A * pull).norm(), 1e-10);
    EXPECT_LT(std::abs(active.dot(pull)), 1e-10);  // a joint in its band is held
    EXPECT_GT(pull.norm(), 1e-3);  // the LWR's self-motion keeps joint 4: holding it leaves the redundancy
  }
}

TEST(Posture, StepIsScaledToTheLargestJointChange) {
  const RobotModel model = lwr4();
  PostureSolver solver(model, settings_for(model));
  const VectorXd q = VectorXd::Zero(model.nv()).cwiseMax(solver.settings().lower).cwiseMin(solver.settings().upper);
  VectorXd next(q.size());
  solver.step(q, solver.evaluate(q, Vector3d(0.6, 0.3, 0.3), Matrix3d::Identity()), q, 0.0, next);
  EXPECT_NEAR((next - q).cwiseAbs().maxCoeff(), solver.settings().max_step, 1e-15);
}

TEST(Posture, ConvergeReachesReachableTargetsInsideTheBounds) {
  RobotModel model = lwr4();
  PostureSolver solver(model, settings_for(model));
  const auto& settings = solver.settings();
  std::mt19937 rng(8);
  const Eigen::Index flange = model.frame_id("flange");
  for (int trial = 0; trial < 10; ++trial) {
    const VectorXd target = random_configuration(rng, settings, 0.5);
    model.update(target, VectorXd::Zero(model.nv()));
    const Vector3d position = model.frame_position(flange);
    const Matrix3d rotation = model.frame_rotation(flange);
    VectorXd q = target + 0.05 * VectorXd::Ones(target.size());
    const VectorXd start = q;
    const Eigen::Index iterations = solver.converge(q, position, rotation, start, 500, 0.1, 500);
    EXPECT_GT(iterations, 0);
    EXPECT_TRUE(solver.converged()) << solver.residual().position_error << " m, "
                                    << solver.residual().orientation_error << " rad";
    EXPECT_TRUE((q.array() >= settings.lower.array()).all() && (q.array() <= settings.upper.array()).all());
    model.update(q, VectorXd::Zero(model.nv()));
    EXPECT_LT((model.frame_position(flange) - position).norm(), 2e-5);
  }
}

TEST(Posture, TrackFollowsTargetsAndStopsAtTheFirstUnreachableOne) {
  RobotModel model = lwr4();
  PostureSolver solver(model, settings_for(model));
  const Eigen::Index flange = model.frame_id("flange");
  VectorXd q = (VectorXd(7) << 0.0, -0.50421, 0.0, 1.29268, 0.0, -0.99564, 0.0).finished();
  model.update(q, VectorXd::Zero(7));
  const Vector3d start = model.frame_position(flange);
  const Matrix3d rotation = model.frame_rotation(flange);
  const Eigen::Index samples = 40;
  RowMajorMatrix positions(samples, 3), joint_positions(samples, 7), jacobians(samples, 6 * 7);
  for (Eigen::Index k = 0; k < samples; ++k)
    positions.row(k) = (start + Vector3d(0.0, 0.002 * static_cast<double>(k), 0.0)).transpose();
  const VectorXd nominal = q, pulls = VectorXd::Constant(samples, 0.05);
  EXPECT_EQ(solver.track(q, positions, rotation, nominal, pulls, 50, joint_positions, jacobians), samples);
  EXPECT_TRUE(solver.accepted());
  for (Eigen::Index k = 0; k < samples; ++k) {
    model.update(joint_positions.row(k).transpose(), VectorXd::Zero(7));
    EXPECT_LT((model.frame_position(flange) - positions.row(k).transpose()).norm(), 1e-3);
    VectorXd sample_q = joint_positions.row(k).transpose();
    const Eigen::MatrixXd A = solver.evaluate(sample_q, positions.row(k).transpose(), rotation).jacobian;
    EXPECT_LT((Eigen::Map<const RowMajorMatrix>(jacobians.row(k).data(), 6, 7) - A).norm(), 1e-15);
  }
  EXPECT_TRUE(q == joint_positions.row(samples - 1).transpose());
  q = nominal;
  positions.row(10) << 3.0, 0.0, 0.5;  // far out of reach
  const Eigen::Index done = solver.track(q, positions, rotation, nominal, pulls, 50, joint_positions, jacobians);
  EXPECT_EQ(done, 11);
  EXPECT_FALSE(solver.accepted());
  EXPECT_GT(solver.residual().position_error, 1.0);
  agonist_test::expect_config_error(
      [&] { solver.track(q, positions.topRows(3), rotation, nominal, pulls, 50, joint_positions, jacobians); },
      "PostureSolver.track");
}

TEST(Posture, FrameReferencesAreTheForwardKinematics) {
  RobotModel model = lwr4();
  RobotModel reference_model = model;
  const std::vector<Eigen::Index> frames{model.frame_id("flange"), model.frame_id("link4")};
  const std::vector<Vector3d> offsets{Vector3d::Zero(), Vector3d(0.0, 0.05, 0.0)};
  std::mt19937 rng(10);
  const PostureSettings settings = settings_for(model);
  RowMajorMatrix q(5, 7), dq(5, 7);
  std::normal_distribution<double> normal;
  for (Eigen::Index k = 0; k < 5; ++k) {
    q.row(k) = random_configuration(rng, settings).transpose();
    for (Eigen::Index j = 0; j < 7; ++j) dq(k, j) = normal(rng);
  }
  const auto references = agonist::frame_references(model, frames, offsets, q, dq);
  ASSERT_EQ(references.size(), 2u);
  RobotModel::Matrix6X jacobian(6, 7);
  for (Eigen::Index k = 0; k < 5; ++k) {
    reference_model.update(q.row(k).transpose(), dq.row(k).transpose());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_TRUE(references[i].positions.row(k).transpose() == reference_model.frame_position(frames[i], offsets[i]));
      const Matrix3d rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
          references[i].rotations.row(k).data());
      EXPECT_TRUE(rotation == reference_model.frame_rotation(frames[i]));
      reference_model.frame_jacobian(frames[i], offsets[i], jacobian);
      EXPECT_LT((references[i].velocities.row(k).transpose() - jacobian * dq.row(k).transpose()).norm(), 1e-14);
    }
  }
  agonist_test::expect_config_error([&] { agonist::frame_references(model, frames, {Vector3d::Zero()}, q, dq); },
                                    "one offset per frame");
  agonist_test::expect_config_error([&] { agonist::frame_references(model, {99999}, {Vector3d::Zero()}, q, dq); },
                                    "frame must be in");
}

TEST(Posture, SettingsOfTheWrongSizeAreRefused) {
  const RobotModel model = lwr4();
  PostureSettings settings = settings_for(model);
  settings.posture_weights = VectorXd::Ones(3);
  agonist_test::expect_config_error([&] { PostureSolver solver(model, settings); }, "posture_weights must have 7");
  settings = settings_for(model);
  settings.frame = -1;
  agonist_test::expect_config_error([&] { PostureSolver solver(model, settings); }, "frame must be in");
}

}  // namespace

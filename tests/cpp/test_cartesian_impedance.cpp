// Franka's Cartesian impedance baseline: the damped projector's identities (its spectrum from the
// SVD of J, ||J N|| <= lambda / 2, the undamped limit), its bound at an exactly singular posture,
// and the composition's torque against J^T F + N tau_ns + C dq computed by hand on the LWR 4+.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "agonist/arm/cartesian_impedance.hpp"
#include "test_support.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::DampedNullspaceProjector;
using agonist::NodePtr;
using agonist::RobotModel;
using agonist::testing::TreeFixture;

Eigen::MatrixXd flange_jacobian(RobotModel& model, const Eigen::VectorXd& q) {
  model.update(q, Eigen::VectorXd::Zero(q.size()));
  RobotModel::Matrix6X jacobian(6, q.size());
  model.frame_jacobian(model.frame_id("flange"), Eigen::Vector3d::Zero(), jacobian);
  return jacobian;
}

TEST(DampedProjector, SpectrumIsLambdaSquaredOverSigmaSquaredPlusLambdaSquared) {
  TreeFixture f;
  const Eigen::MatrixXd jacobian = flange_jacobian(*f.model, f.q0);
  for (double lambda : {0.05, 0.2, 1.0}) {
    DampedNullspaceProjector<> projector(6, 7, lambda);
    const Eigen::MatrixXd nullspace = projector.update(jacobian);
    EXPECT_LT((nullspace - nullspace.transpose()).norm(), 1e-12);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian);
    Eigen::VectorXd expected = Eigen::VectorXd::Ones(7);  // 1 on the kernel of J
    for (Eigen::Index i = 0; i < 6; ++i) {
      const double s = svd.singularValues()[i];
      expected[i] = lambda * lambda / (s * s + lambda * lambda);
    }
    Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(nullspace).eigenvalues();
    std::sort(expected.data(), expected.data() + 7);
    EXPECT_LT((eigenvalues - expected).cwiseAbs().maxCoeff(), 1e-10) << "lambda " << lambda;
    // The damping's leak into the task: ||J N||_2 = max s lambda^2 / (s^2 + lambda^2) <= lambda / 2.
    Eigen::JacobiSVD<Eigen::MatrixXd> leak(jacobian * nullspace);
    EXPECT_LE(leak.singularValues()[0], lambda / 2 + 1e-12);
  }
}

TEST(DampedProjector, TendsToTheExactProjectorAsLambdaVanishes) {
  TreeFixture f;
  const Eigen::MatrixXd jacobian = flange_jacobian(*f.model, f.q0);
  const Eigen::MatrixXd exact = Eigen::MatrixXd::Identity(7, 7) -
                                jacobian.completeOrthogonalDecomposition().pseudoInverse() * jacobian;
  const double smallest = Eigen::JacobiSVD<Eigen::MatrixXd>(jacobian).singularValues()[5];
  double previous = std::numeric_limits<double>::infinity();
  for (double lambda : {1e-1, 1e-2, 1e-3}) {
    DampedNullspaceProjector<> projector(6, 7, lambda);
    const Eigen::MatrixXd nullspace = projector.update(jacobian);
    const double distance = (nullspace - exact).norm();
    EXPECT_LT(distance, previous);
    previous = distance;
    // J N: s lambda^2 / (s^2 + lambda^2) <= lambda^2 / s_min, so the task force is untouched to O(lambda^2).
    EXPECT_LE(Eigen::JacobiSVD<Eigen::MatrixXd>(jacobian * nullspace).singularValues()[0],
              lambda * lambda / smallest + 1e-12);
  }
}

TEST(DampedProjector, BoundedAtTheStretchedPostureAndZeroOnBadInput) {
  TreeFixture f;
  const Eigen::MatrixXd jacobian = flange_jacobian(*f.model, Eigen::VectorXd::Zero(7));  // straight up: singular
  EXPECT_LT(Eigen::JacobiSVD<Eigen::MatrixXd>(jacobian).singularValues()[5], 1e-9);
  DampedNullspaceProjector<> projector(6, 7);
  const Eigen::MatrixXd nullspace = projector.update(jacobian);
  ASSERT_TRUE(nullspace.allFinite());
  const Eigen::VectorXd torque = Eigen::VectorXd::LinSpaced(7, -20.0, 30.0);
  EXPECT_LE((nullspace * torque).norm(), torque.norm() * (1 + 1e-12));
  EXPECT_FALSE(projector.fault());
  Eigen::MatrixXd bad = jacobian;
  bad(2, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(projector.update(bad).norm(), 0.0);
  EXPECT_TRUE(projector.fault());
  agonist_test::expect_config_error([] { DampedNullspaceProjector<>(6, 7, 0.0); }, "damping (lambda)");
  agonist_test::expect_config_error([] { DampedNullspaceProjector<>(6, 7, std::nan("")); }, "damping (lambda)");
}

TEST(CartesianImpedance, TorqueIsTheTaskPlusTheProjectedPosturePlusCoriolis) {
  TreeFixture f;
  auto impedance = std::make_shared<agonist::LinearImpedance<>>(agonist::LinearImpedance<>::diagonal(
      (Eigen::VectorXd(6) << 200, 200, 200, 10, 10, 10).finished(),
      (Eigen::VectorXd(6) << 28.3, 28.3, 28.3, 6.3, 6.3, 6.3).finished()));
  auto task = std::make_shared<agonist::FrameTask>(
      *f.model, "flange", agonist::TaskLaw(impedance),
      std::vector<agonist::FrameAxis>{agonist::FrameAxis::x, agonist::FrameAxis::y, agonist::FrameAxis::z,
                                      agonist::FrameAxis::rx, agonist::FrameAxis::ry, agonist::FrameAxis::rz});
  task->set_target_position(f.ee->target_position() + Eigen::Vector3d(0.02, -0.01, 0.03));
  task->set_target_rotation(f.ee->target_rotation());
  for (bool coriolis : {true, false}) {
    auto root = std::make_shared<agonist::CartesianImpedance>(task, f.joints, 0.2, coriolis);
    agonist::Controller controller(f.model, root);
    const Eigen::VectorXd q = f.q0 + 0.03 * Eigen::VectorXd::Ones(7);
    const Eigen::VectorXd dq = Eigen::VectorXd::LinSpaced(7, -0.4, 0.5);
    const Eigen::VectorXd tau = controller.torque(f.state(q, dq));
    DampedNullspaceProjector<> projector(6, 7, 0.2);
    Eigen::VectorXd expected = task->jacobian().transpose() * impedance->force();
    expected += projector.update(task->jacobian()) * f.joints->torque();
    if (coriolis) expected += f.model->nonlinear_effects() - f.model->gravity();
    EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(controller.fault(), agonist::FaultReason::none);
  }
}

TEST(CartesianImpedance, FiniteAtTheStretchedPostureAndRefusesBadParts) {
  TreeFixture f;
  auto root = std::make_shared<agonist::CartesianImpedance>(f.ee, f.joints);
  agonist::Controller controller(f.model, root);
  const Eigen::VectorXd tau = controller.torque(f.state(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7)));
  EXPECT_TRUE(tau.allFinite());
  EXPECT_EQ(controller.fault(), agonist::FaultReason::none);
  agonist_test::expect_config_error([&] { agonist::CartesianImpedance(nullptr, f.joints); }, "CartesianImpedance");
  agonist_test::expect_config_error([&] { agonist::CartesianImpedance(f.ee, f.joints, -0.1); }, "damping (lambda)");
}

}  // namespace

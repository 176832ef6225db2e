// The control tree on the LWR 4+ model: superposition is the sum of J^T h computed by hand with
// the core, the projection's identities hold, nested nodes see the tick's context (gravity, the
// force reading), and bad input returns the safe output with a named fault reason.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "tree_fixture.hpp"

namespace {

using agonist::Controller;
using agonist::FaultReason;
using agonist::NodePtr;
using agonist::RobotModel;
using agonist::testing::TreeFixture;

Eigen::VectorXd perturbed(const Eigen::VectorXd& q, double scale, unsigned seed) {
  std::srand(seed);
  return q + scale * Eigen::VectorXd::Random(q.size());
}

TEST(Tree, SuperpositionIsTheSumOfJTransposeH) {
  TreeFixture f;
  TreeFixture reference;  // the same laws, ticked by hand
  auto root = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow, f.joints});
  Controller controller(f.model, root);
  RobotModel& model = *reference.model;
  for (unsigned k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = perturbed(f.q0, 0.05, k), dq = perturbed(Eigen::VectorXd::Zero(7), 0.3, k + 100);
    const Eigen::VectorXd tau = controller.torque(f.state(q, dq));
    model.update(q, dq);
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(7);
    for (auto [law, frame, rows] : {std::tuple{reference.ee_law, "flange", 6}, std::tuple{reference.elbow_law, "link4", 3}}) {
      const Eigen::Index id = model.frame_id(frame);
      RobotModel::Matrix6X jacobian(6, 7);
      model.frame_jacobian(id, Eigen::Vector3d::Zero(), jacobian);
      const Eigen::MatrixXd j = jacobian.topRows(rows);
      Eigen::VectorXd error(rows);
      error.head<3>() = (frame == std::string("flange") ? reference.ee : reference.elbow)->target_position() -
                        model.frame_position(id);
      if (rows == 6) error.tail<3>() = agonist::orientation_error(reference.ee->target_rotation(), model.frame_rotation(id));
      const Eigen::VectorXd velocity = j * dq;
      expected += j.transpose() * law->update(error, -velocity, velocity);
    }
    expected += reference.joint_law->update(f.q0 - q, dq);
    EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-10) << "tick " << k;
    EXPECT_EQ(controller.fault(), FaultReason::none);
  }
}

TEST(Tree, ProjectionKeepsThePrimaryFreeOfTheSecondary) {
  for (auto weighting : {agonist::Weighting::identity, agonist::Weighting::mass}) {
    TreeFixture f;
    auto root = std::make_shared<agonist::NullspaceProjection>(std::vector<agonist::TaskPtr>{f.ee},
                                                                   std::vector<NodePtr>{f.joints}, weighting);
    Controller controller(f.model, root);
    const Eigen::VectorXd q = perturbed(f.q0, 0.05, 3), dq = Eigen::VectorXd::Zero(7);
    const Eigen::VectorXd tau = controller.torque(f.state(q, dq));
    const Eigen::MatrixXd inverse_weighting =
        weighting == agonist::Weighting::mass ? Eigen::MatrixXd(f.model->mass_matrix().inverse())
                                              : Eigen::MatrixXd::Identity(7, 7);
    // J W^-1 (tau - tau_1) = 0: the secondary torque does not disturb the primary task.
    const Eigen::VectorXd secondary_part = tau - f.ee->torque();
    EXPECT_LT((f.ee->jacobian() * inverse_weighting * secondary_part).norm(), 1e-8 * (1.0 + f.joints->torque().norm()));
  }
}

TEST(Tree, NestedGravityCompensationIsKept) {
  TreeFixture f;
  auto inner = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.elbow}, true);
  auto outer = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{inner});
  Controller alone(f.model, inner), wrapped(f.model, outer);
  const Eigen::VectorXd tau_alone = alone.torque(f.state(f.q0, Eigen::VectorXd::Zero(7)));
  f.elbow->reset();
  const Eigen::VectorXd tau_wrapped = wrapped.torque(f.state(f.q0, Eigen::VectorXd::Zero(7)));
  EXPECT_GT(f.model->gravity().norm(), 1.0);
  EXPECT_LT((tau_alone - f.model->gravity()).norm(), 1e-9);
  EXPECT_LT((tau_wrapped - tau_alone).norm(), 1e-12);
}

TEST(Tree, NestedForceFeedbackReadsTheTicksForce) {
  TreeFixture f;
  auto feedback = std::make_shared<agonist::ForceFeedback>(f.elbow, 5.0, 0.0, 0, 0.01, 1e-3);
  auto root = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{
      std::make_shared<agonist::Superposition>(std::vector<NodePtr>{feedback})});
  Controller controller(f.model, root);
  agonist::RobotState state = f.state(f.q0, Eigen::VectorXd::Zero(7));
  const double before = feedback->haptic().reference();
  state.has_force = true;
  for (double force : {0.0, 1.0, 2.0}) {
    state.force = force;
    controller.torque(state);
  }
  EXPECT_EQ(controller.fault(), FaultReason::none);
  EXPECT_NE(feedback->haptic().reference(), before) << "the exploration moved the reference";
  state.has_force = false;
  Controller without(f.model, root);
  without.torque(state);
  EXPECT_EQ(without.fault(), FaultReason::missing_reading);
}

TEST(Tree, BadInputGivesTheSafeOutputAndANamedReason) {
  TreeFixture f;
  auto root = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow}, true);
  Controller controller(f.model, root);
  const Eigen::VectorXd good = controller.torque(f.state(f.q0, Eigen::VectorXd::Zero(7)));
  Eigen::VectorXd bad = f.q0;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd safe = controller.torque(f.state(bad, Eigen::VectorXd::Zero(7)));
  EXPECT_EQ(controller.fault(), FaultReason::non_finite_input);
  EXPECT_TRUE(safe.allFinite());
  EXPECT_LT((safe - good).norm(), 1e-9) << "g(q) of the last good tick (the tasks were at their targets)";
  controller.reset();
  controller.torque(f.state(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(7)));
  EXPECT_EQ(controller.fault(), FaultReason::size_mismatch);
  controller.reset();
  EXPECT_THROW(agonist::FrameTask(*f.model, "link4", agonist::TaskLaw(f.elbow_law),
                                  std::vector<agonist::FrameAxis>{agonist::FrameAxis::x}),
               agonist::ConfigError) << "one axis for a 3-axis law";
  EXPECT_THROW(RobotModel::load("/nonexistent.urdf"), agonist::ConfigError);
  EXPECT_THROW(f.model->frame_id("elbow_link"), agonist::ConfigError);
}

TEST(Tree, TelemetryLayoutCoversTheVector) {
  TreeFixture f;
  auto root = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow, f.joints});
  Controller controller(f.model, root);
  controller.torque(f.state(perturbed(f.q0, 0.02, 9), Eigen::VectorXd::Zero(7)));
  Eigen::Index covered = 0;
  for (const auto& slot : controller.telemetry_layout()) {
    EXPECT_EQ(slot.offset, covered) << slot.name;
    covered += slot.size;
  }
  EXPECT_EQ(covered, controller.telemetry().size());
  EXPECT_TRUE(controller.telemetry().allFinite());
}

}  // namespace

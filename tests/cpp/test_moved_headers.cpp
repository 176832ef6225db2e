// The header paths before 0.2 still compile, each with a note naming its new path, and a program
// written against them builds and runs a tree (they go in 0.3).
#include <memory>

#include <gtest/gtest.h>

#include "agonist/composition.hpp"
#include "agonist/model/cartesian_impedance.hpp"
#include "agonist/model/compositions.hpp"
#include "agonist/model/controller.hpp"
#include "agonist/model/joint_limit_barrier.hpp"
#include "agonist/model/posture.hpp"
#include "agonist/model/robot_model.hpp"
#include "agonist/model/tasks.hpp"
#include "source_paths.hpp"

TEST(MovedHeaders, AProgramOnTheOldPathsRunsATree) {
  using namespace agonist;
  auto model = std::make_shared<RobotModel>(RobotModel::load(agonist_test::models_dir() + "/kuka_lwr4.xml"));
  auto barrier = std::make_shared<JointLimitBarrier>(*model, 0.1, Eigen::VectorXd::Constant(model->nv(), 10.0));
  Controller controller(model, std::make_shared<Superposition>(std::vector<NodePtr>{barrier}));
  RobotState state;
  state.q = model->neutral();
  state.dq = Eigen::VectorXd::Zero(model->nv());
  const Eigen::VectorXd tau = controller.torque(state);
  EXPECT_EQ(tau.size(), model->nv());
  EXPECT_EQ(controller.fault(), FaultReason::none);
  SuccessiveProjector projector({1, 1}, model->nv());
  EXPECT_EQ(projector.levels(), 3);  // two projected levels and the last one
}

// The header paths before 0.2 still compile, each with a note naming its new path, and name the
// parts of the new headers (they go in 0.3). Only parsed here: the tree tests instantiate the parts.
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

TEST(MovedHeaders, TheOldPathsNameTheNewHeadersParts) {
  using namespace agonist;
  const RobotModel model = RobotModel::load(agonist_test::models_dir() + "/kuka_lwr4.xml");
  EXPECT_EQ(model.nv(), 7);
  SuccessiveProjector projector({1, 1}, model.nv());
  EXPECT_EQ(projector.levels(), 3);  // two projected levels and the last one
}

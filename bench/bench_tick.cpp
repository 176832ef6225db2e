// Cost of a whole C++ control tick, as ratios to the Pinocchio work it cannot avoid, measured in
// the same run (the machine is shared and noisy, so only ratios are meaningful):
// - floor: forwardKinematics + computeJointJacobians + two getFrameJacobian (LOCAL_WORLD_ALIGNED);
// - the tick: Controller::torque over the model update, an end-effector 6-D FIC, an elbow 3-D
//   FIC and their superposition (paper 000's controller);
// - the same tick under nullspace projection with W = M(q), against the superposition tick.
// Rounds are interleaved and the median is reported; the last line is one JSON object of ratios.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/mjcf.hpp>

#include "agonist/agonist.hpp"
#include "agonist/arm/controller.hpp"
#include "source_paths.hpp"
#include "timing.hpp"

namespace {

using agonist::bench::median;
using agonist::bench::print_ratios_json;
using agonist::bench::time_per_call;

constexpr int kCalls = 20000;
constexpr int kRounds = 15;

}  // namespace

int main(int argc, char** argv) {
  const bool smoke = agonist::bench::smoke_run(argc, argv, "bench_tick");
  const int calls = smoke ? 20 : kCalls, rounds = smoke ? 1 : kRounds;
  const std::string path = agonist_test::models_dir() + "/kuka_lwr4.xml";
  pinocchio::Model pin_model;
  pinocchio::mjcf::buildModel(path, pin_model);
  pinocchio::Data pin_data(pin_model);
  const auto flange = pin_model.getFrameId("flange"), link4 = pin_model.getFrameId("link4");
  Eigen::Matrix<double, 6, Eigen::Dynamic> j_flange = Eigen::MatrixXd::Zero(6, 7), j_link4 = j_flange;

  using agonist::FrameAxis;
  using agonist::NodePtr;
  auto model = std::make_shared<agonist::RobotModel>(agonist::RobotModel::load(path));
  const agonist::Sigmoid translation(5000, 0.005, 0.006, 150), rotation(100, 0.057, 0.63, 100);
  auto ee_law = std::make_shared<agonist::FractalImpedance<>>(
      std::vector<agonist::Profile>{translation, translation, translation, rotation, rotation, rotation});
  auto elbow_law = std::make_shared<agonist::FractalImpedance<>>(
      std::vector<agonist::Profile>(3, agonist::Sigmoid(5000, 0.01, 0.011, 50)));
  auto ee = std::make_shared<agonist::FrameTask>(
      *model, "flange", agonist::TaskLaw(ee_law),
      std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z, FrameAxis::rx, FrameAxis::ry, FrameAxis::rz});
  auto elbow = std::make_shared<agonist::FrameTask>(*model, "link4", agonist::TaskLaw(elbow_law),
                                                    std::vector<FrameAxis>{FrameAxis::x, FrameAxis::y, FrameAxis::z});
  const Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0).finished();
  model->update(q0, Eigen::VectorXd::Zero(7));
  ee->set_target_position(model->frame_position(model->frame_id("flange")) + Eigen::Vector3d(0.003, 0.0, 0.0));
  ee->set_target_rotation(model->frame_rotation(model->frame_id("flange")));
  elbow->set_target_position(model->frame_position(model->frame_id("link4")));
  agonist::Controller superposition(model, std::make_shared<agonist::Superposition>(std::vector<NodePtr>{ee, elbow}));
  agonist::Controller projection(model, std::make_shared<agonist::NullspaceProjection>(
                                            std::vector<agonist::TaskPtr>{ee}, std::vector<NodePtr>{elbow},
                                            agonist::Weighting::mass));

  // States cycle along a small motion so that every tick sees new inputs.
  std::vector<agonist::RobotState> states(64);
  for (std::size_t k = 0; k < states.size(); ++k) {
    states[k].q = q0 + 0.01 * std::sin(0.1 * static_cast<double>(k)) * Eigen::VectorXd::Ones(7);
    states[k].dq = 0.1 * std::cos(0.1 * static_cast<double>(k)) * Eigen::VectorXd::Ones(7);
  }
  const auto state = [&](int i) -> const agonist::RobotState& { return states[static_cast<std::size_t>(i) % states.size()]; };
  double sink = 0.0;

  struct Case {
    std::string name;
    std::function<void(int)> body;
    std::vector<double> ns;
  };
  std::vector<Case> cases{
      {"floor: Pinocchio FK + joint Jacobians + 2 frame Jacobians", [&](int i) {
         pinocchio::forwardKinematics(pin_model, pin_data, state(i).q);
         pinocchio::computeJointJacobians(pin_model, pin_data, state(i).q);
         pinocchio::getFrameJacobian(pin_model, pin_data, flange, pinocchio::LOCAL_WORLD_ALIGNED, j_flange);
         pinocchio::getFrameJacobian(pin_model, pin_data, link4, pinocchio::LOCAL_WORLD_ALIGNED, j_link4);
         sink += j_flange(0, 0) + j_link4(0, 0);
       }, {}},
      {"tick: Superposition(ee 6-D FIC, elbow 3-D FIC)", [&](int i) { sink += superposition.torque(state(i))[0]; }, {}},
      {"tick: NullspaceProjection(ee; elbow), W = M(q)", [&](int i) { sink += projection.torque(state(i))[0]; }, {}},
  };
  for (int round = 0; round < rounds; ++round)
    for (Case& c : cases) c.ns.push_back(time_per_call(c.body, calls));

  const double floor = median(cases[0].ns), superposed = median(cases[1].ns);
  std::printf("agonist C++ tick benchmark: median of %d rounds of %d ticks\n", rounds, calls);
  std::printf("%-58s %10s %8s\n", "call", "ns/tick", "ratio");
  std::vector<std::pair<std::string, double>> ratios;
  for (const Case& c : cases) {
    std::printf("%-58s %10.1f %8.2f\n", c.name.c_str(), median(c.ns), median(c.ns) / floor);
    ratios.emplace_back(c.name + " / floor", median(c.ns) / floor);
  }
  std::printf("%-58s %19.2f\n", "projection tick / superposition tick", median(cases[2].ns) / superposed);
  ratios.emplace_back("projection tick / superposition tick", median(cases[2].ns) / superposed);
  print_ratios_json(ratios);
  return sink == 12345.678 ? 1 : 0;
}

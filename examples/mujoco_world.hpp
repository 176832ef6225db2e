// The simulated arm of the C++ examples: one of the bundled MJCF models in MuJoCo, through its C
// API, built as agonist.sim.World builds it in Python (the arm's own gravity compensation and the
// joint friction as options), so that a C++ example and its Python twin step the same physics.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

namespace examples {

/// The bundled model `name` (e.g. "kuka_lwr4"), or the path given on the command line.
inline std::string model_path(int argc, char** argv, const char* name) {
  if (argc > 1) return argv[1];
  return std::string(AGONIST_MODELS_DIR) + "/" + name + ".xml";
}

/// The whole number of physics steps in one control period 1/rate [Hz] (agonist.sim's
/// physics_steps_per_tick).
inline int physics_steps_per_tick(double rate, double timestep) {
  const double steps = 1.0 / (rate * timestep);
  if (steps < 1.0 - 1e-9 || std::abs(steps - std::round(steps)) > 1e-6 * steps)
    throw std::runtime_error("the control period is not a whole number of physics steps");
  return static_cast<int>(std::lround(steps));
}

/// How World changes the file's model.
struct WorldOptions {
  /// The arm adds its own exact g(q) to every command (as KUKA FRI and libfranka do), through
  /// its actuators, whose torque limits then bound command + g(q).
  bool robot_gravity_compensation = false;
  double viscous_friction = 0.0;  ///< added to every joint's damping [N m s/rad]
  double coulomb_friction = 0.0;  ///< added to every joint's frictionloss [N m]
  double timestep = 0.0;          ///< the physics step [s]; 0 keeps the file's
};

namespace detail {

inline std::string element_name(mjsElement* element) { return mjs_getString(mjs_getName(element)); }

/// World's _compensate_gravity: every body's weight through its joints' actuators (gravcomp
/// routed with actgravcomp), each actuated joint's actuator torque limited to ctrlrange x |gear|.
inline void compensate_gravity(mjSpec* spec) {
  std::vector<std::pair<std::string, std::array<double, 2>>> limits;
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_ACTUATOR); e != nullptr; e = mjs_nextElement(spec, e)) {
    const mjsActuator* actuator = mjs_asActuator(e);
    const double gear = std::abs(actuator->gear[0]);
    const double low = actuator->ctrlrange[0] * gear, high = actuator->ctrlrange[1] * gear;
    if (actuator->ctrllimited != mjLIMITED_FALSE && high > low)
      limits.push_back({mjs_getString(actuator->target), {low, high}});
  }
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_BODY); e != nullptr; e = mjs_nextElement(spec, e))
    if (element_name(e) != "world") mjs_asBody(e)->gravcomp = 1.0;
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_JOINT); e != nullptr; e = mjs_nextElement(spec, e)) {
    mjsJoint* joint = mjs_asJoint(e);
    joint->actgravcomp = 1;
    for (const auto& [target, range] : limits) {
      if (target != element_name(e)) continue;
      joint->actfrclimited = mjLIMITED_TRUE;
      joint->actfrcrange[0] = range[0];
      joint->actfrcrange[1] = range[1];
    }
  }
}

/// World's friction: the viscous friction is added to a joint's linear damping coefficient (the
/// first of MuJoCo's damping polynomial), the Coulomb friction to its frictionloss.
inline void add_friction(mjSpec* spec, double viscous, double coulomb) {
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_JOINT); e != nullptr; e = mjs_nextElement(spec, e)) {
    mjsJoint* joint = mjs_asJoint(e);
    joint->damping[0] += viscous;
    joint->frictionloss += coulomb;
  }
}

}  // namespace detail

/// The simulated arm: the compiled model and its data.
class World {
 public:
  World(const std::string& path, const WorldOptions& options)
      : model_(compile(path, options), mj_deleteModel),
        data_(nullptr, mj_deleteData),
        scratch_(nullptr, mj_deleteData) {
    if (options.timestep > 0.0) model_->opt.timestep = options.timestep;
    data_.reset(mj_makeData(model_.get()));
    scratch_.reset(mj_makeData(model_.get()));
    mj_forward(model_.get(), data_.get());
  }

  /// World.reset: the arm at q [rad], at rest, time 0.
  void reset(const Eigen::VectorXd& q) {
    mj_resetData(model_.get(), data_.get());
    Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = q;
    mj_forward(model_.get(), data_.get());
  }

  const mjModel* model() const { return model_.get(); }
  double timestep() const { return model_->opt.timestep; }
  Eigen::Map<const Eigen::VectorXd> q() const { return {data_->qpos, model_->nq}; }
  Eigen::Map<const Eigen::VectorXd> dq() const { return {data_->qvel, model_->nv}; }

  /// ctrl = torque [N m], held over `steps` physics steps (a zero-order hold).
  void step(const Eigen::VectorXd& torque, int steps) {
    Eigen::Map<Eigen::VectorXd>(data_->ctrl, model_->nu) = torque;
    for (int i = 0; i < steps; ++i) mj_step(model_.get(), data_.get());
  }

  /// |tau| limits [N m] of the actuators, |ctrlrange| x |gear| of each motor, as agonist.Robot
  /// reads them from the MJCF file (what a real arm's torque interface refuses beyond).
  Eigen::VectorXd torque_limits() const {
    Eigen::VectorXd limits(model_->nu);
    for (int i = 0; i < model_->nu; ++i) {
      if (model_->actuator_ctrllimited[i] == 0)
        throw std::runtime_error("actuator " + std::to_string(i) + " has no torque limit (ctrlrange)");
      const double* range = model_->actuator_ctrlrange + 2 * i;
      limits[i] = std::min(std::abs(range[0]), std::abs(range[1])) * std::abs(model_->actuator_gear[6 * i]);
    }
    return limits;
  }

  /// The true world position [m] of a site (or else a body) at the configuration q [rad]
  /// (World.frame_poses): forward kinematics on scratch data, the arm's own state untouched.
  Eigen::Vector3d position(const std::string& name, const Eigen::Ref<const Eigen::VectorXd>& q) {
    const int site = mj_name2id(model_.get(), mjOBJ_SITE, name.c_str());
    const int body = site >= 0 ? -1 : mj_name2id(model_.get(), mjOBJ_BODY, name.c_str());
    if (site < 0 && body < 0) throw std::runtime_error("the world has no site or body '" + name + "'");
    Eigen::Map<Eigen::VectorXd>(scratch_->qpos, model_->nq) = q;
    mj_kinematics(model_.get(), scratch_.get());
    const mjtNum* origin = site >= 0 ? scratch_->site_xpos + 3 * site : scratch_->xpos + 3 * body;
    return Eigen::Map<const Eigen::Vector3d>(origin);
  }

 private:
  static mjModel* compile(const std::string& path, const WorldOptions& options) {
    char error[1024] = "";
    mjSpec* spec = mj_parseXML(path.c_str(), nullptr, error, sizeof error);
    if (spec == nullptr) throw std::runtime_error("MuJoCo cannot read '" + path + "': " + error);
    if (options.robot_gravity_compensation) detail::compensate_gravity(spec);
    detail::add_friction(spec, options.viscous_friction, options.coulomb_friction);
    mjModel* model = mj_compile(spec, nullptr);
    const std::string message = mjs_getError(spec);
    mj_deleteSpec(spec);
    if (model == nullptr) throw std::runtime_error("MuJoCo cannot compile '" + path + "': " + message);
    return model;
  }

  std::unique_ptr<mjModel, decltype(&mj_deleteModel)> model_;
  std::unique_ptr<mjData, decltype(&mj_deleteData)> data_;
  std::unique_ptr<mjData, decltype(&mj_deleteData)> scratch_;
};

}  // namespace examples

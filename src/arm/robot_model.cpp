// agonist model layer: RobotModel on Pinocchio C++ (see include/agonist/arm/robot_model.hpp).
#include "agonist/arm/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/mjcf.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "agonist/validation.hpp"

namespace agonist {

namespace {

bool ends_with(const std::string& text, const std::string& suffix) {
  if (suffix.size() > text.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), text.rbegin(),
                    [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

std::string joined(const std::vector<std::string>& names) {
  std::ostringstream text;
  for (std::size_t i = 0; i < names.size(); ++i) text << (i ? ", " : "") << names[i];
  return text.str();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

}  // namespace

struct RobotModel::Implementation {
  pinocchio::Model model;
  pinocchio::Data data;
  std::string source;
  std::vector<std::string> joint_names;
  std::vector<std::string> frame_names;
  Eigen::VectorXd q;
  Eigen::VectorXd dq;
  std::uint64_t updates = 0;
  mutable Eigen::MatrixXd mass_matrix;
  mutable Eigen::VectorXd gravity;
  mutable Eigen::VectorXd nonlinear_effects;
  mutable bool mass_matrix_fresh = false;
  mutable bool gravity_fresh = false;
  mutable bool nonlinear_effects_fresh = false;

  Implementation(pinocchio::Model model_in, std::string source_in)
      : model(std::move(model_in)), data(model), source(std::move(source_in)) {
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
      joint_names.push_back(model.names[j]);
    for (const auto& frame : model.frames) frame_names.push_back(frame.name);
    q = pinocchio::neutral(model);
    dq = Eigen::VectorXd::Zero(model.nv);
    mass_matrix = Eigen::MatrixXd::Zero(model.nv, model.nv);
    gravity = nonlinear_effects = Eigen::VectorXd::Zero(model.nv);
    compute_kinematics();
  }

  pinocchio::SE3 placement_of(Eigen::Index frame) const noexcept {
    const pinocchio::Frame& f = model.frames[static_cast<std::size_t>(frame)];
    return data.oMi[f.parentJoint] * f.placement;
  }

  void compute_kinematics() {
    // The joints' placements and Jacobians; a frame's placement is formed when it is asked for
    // (placement_of), so a tick pays only for the frames its tasks read.
    pinocchio::computeJointJacobians(model, data, q);
    mass_matrix_fresh = gravity_fresh = nonlinear_effects_fresh = false;
  }
};

RobotModel::RobotModel(std::unique_ptr<Implementation> implementation) : implementation_(std::move(implementation)) {}
RobotModel::RobotModel(const RobotModel& other)
    : implementation_(std::make_unique<Implementation>(*other.implementation_)) {}
RobotModel& RobotModel::operator=(const RobotModel& other) {
  if (this != &other) implementation_ = std::make_unique<Implementation>(*other.implementation_);
  return *this;
}
RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;
RobotModel::~RobotModel() = default;

RobotModel RobotModel::load(const std::string& path) {
  pinocchio::Model model;
  const bool urdf = ends_with(path, ".urdf");
  try {
    if (urdf) {
      pinocchio::urdf::buildModel(path, model);
    } else {
      pinocchio::mjcf::buildModel(path, model);
    }
  } catch (const std::exception& error) {
    throw ConfigError(std::string("RobotModel: cannot read the ") + (urdf ? "URDF" : "MJCF") + " file '" + path +
                      "': " + error.what());
  }
  if (model.nv == 0) throw ConfigError("RobotModel: the file '" + path + "' has no joints");
  return RobotModel(std::make_unique<Implementation>(std::move(model), path));
}

RobotModel RobotModel::scaled(const Eigen::VectorXd& lengths, const Eigen::VectorXd& masses) const {
  const pinocchio::Model& original = implementation_->model;
  const Eigen::Index joints = original.njoints - 1;
  for (const auto& [name, factors] : {std::pair{"lengths", &lengths}, std::pair{"masses", &masses}}) {
    detail::require_size("RobotModel.scaled", name, joints, factors->size());
    for (Eigen::Index j = 0; j < joints; ++j)
      detail::require_positive("RobotModel.scaled", std::string(name) + "[" + std::to_string(j) + "]", (*factors)[j]);
  }
  // Index 0 is the universe: its frames and children keep their placements.
  const auto length = [&](std::size_t joint) { return joint == 0 ? 1.0 : lengths[static_cast<Eigen::Index>(joint) - 1]; };
  const auto mass = [&](std::size_t joint) { return joint == 0 ? 1.0 : masses[static_cast<Eigen::Index>(joint) - 1]; };
  pinocchio::Model model = original;
  for (std::size_t j = 1; j < static_cast<std::size_t>(model.njoints); ++j) {
    model.jointPlacements[j].translation() *= length(model.parents[j]);
    const pinocchio::Inertia& inertia = original.inertias[j];
    const double l = length(j), m = mass(j);
    pinocchio::Symmetric3 rotational = inertia.inertia();
    rotational.data() *= m * l * l;
    model.inertias[j] = pinocchio::Inertia(inertia.mass() * m, inertia.lever() * l, rotational);
  }
  for (auto& frame : model.frames) frame.placement.translation() *= length(frame.parentJoint);
  std::ostringstream source;
  source << implementation_->source << " (lengths x [" << lengths.transpose() << "], masses x ["
         << masses.transpose() << "])";
  return RobotModel(std::make_unique<Implementation>(std::move(model), source.str()));
}

Eigen::Index RobotModel::nq() const noexcept { return implementation_->model.nq; }
Eigen::Index RobotModel::nv() const noexcept { return implementation_->model.nv; }
const std::string& RobotModel::source() const noexcept { return implementation_->source; }
const std::vector<std::string>& RobotModel::joint_names() const noexcept { return implementation_->joint_names; }
const std::vector<std::string>& RobotModel::frame_names() const noexcept { return implementation_->frame_names; }

Eigen::Index RobotModel::frame_id(const std::string& name) const {
  const auto& names = implementation_->frame_names;
  const auto found = std::find(names.begin(), names.end(), name);
  if (found == names.end())
    throw ConfigError("RobotModel: unknown frame '" + name + "' in " + implementation_->source +
                      "; frames: " + joined(names));
  return found - names.begin();
}

Eigen::Index RobotModel::joint_index(const std::string& name) const {
  const auto& names = implementation_->joint_names;
  const auto found = std::find(names.begin(), names.end(), name);
  if (found == names.end())
    throw ConfigError("RobotModel: unknown joint '" + name + "' in " + implementation_->source +
                      "; joints: " + joined(names));
  return found - names.begin();
}

Eigen::VectorXd RobotModel::neutral() const { return pinocchio::neutral(implementation_->model); }
Eigen::VectorXd RobotModel::lower_limits() const { return implementation_->model.lowerPositionLimit; }
Eigen::VectorXd RobotModel::upper_limits() const { return implementation_->model.upperPositionLimit; }
Eigen::VectorXd RobotModel::effort_limits() const { return implementation_->model.effortLimit; }

bool RobotModel::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& dq) noexcept {
  Implementation& self = *implementation_;
  if (q.size() != self.model.nq || dq.size() != self.model.nv || !q.allFinite() || !dq.allFinite()) return false;
  self.q = q;
  self.dq = dq;
  self.compute_kinematics();
  ++self.updates;
  return true;
}

const Eigen::VectorXd& RobotModel::q() const noexcept { return implementation_->q; }
const Eigen::VectorXd& RobotModel::dq() const noexcept { return implementation_->dq; }
std::uint64_t RobotModel::updates() const noexcept { return implementation_->updates; }

Eigen::Vector3d RobotModel::frame_position(Eigen::Index frame) const noexcept {
  return implementation_->placement_of(frame).translation();
}

Eigen::Vector3d RobotModel::frame_position(Eigen::Index frame, const Eigen::Vector3d& offset) const noexcept {
  const pinocchio::SE3 placement = implementation_->placement_of(frame);
  return placement.translation() + placement.rotation() * offset;
}

Eigen::Matrix3d RobotModel::frame_rotation(Eigen::Index frame) const noexcept {
  return implementation_->placement_of(frame).rotation();
}

void RobotModel::frame_pose(Eigen::Index frame, const Eigen::Vector3d& offset, Eigen::Vector3d& position,
                            Eigen::Matrix3d& rotation) const noexcept {
  const pinocchio::SE3 placement = implementation_->placement_of(frame);
  rotation = placement.rotation();
  position = placement.translation() + placement.rotation() * offset;
}

Eigen::Matrix4d RobotModel::frame_in_joint(Eigen::Index frame) const noexcept {
  return implementation_->model.frames[static_cast<std::size_t>(frame)].placement.toHomogeneousMatrix();
}

bool RobotModel::frame_jacobian(Eigen::Index frame, const Eigen::Vector3d& offset,
                                Eigen::Ref<Matrix6X> out) const noexcept {
  Implementation& self = *implementation_;
  if (out.cols() != self.model.nv) return false;
  out.setZero();  // Pinocchio fills only the columns of the joints that move the frame
  pinocchio::getFrameJacobian(self.model, self.data, static_cast<pinocchio::FrameIndex>(frame),
                              pinocchio::LOCAL_WORLD_ALIGNED, out);
  if (!offset.isZero(0.0)) {
    // v_p = v + w x (R offset): the linear rows gain -[R offset]x times the angular rows.
    const Eigen::Vector3d lever = self.placement_of(frame).rotation() * offset;
    out.topRows<3>().noalias() -= skew(lever) * out.bottomRows<3>();  // the rows do not overlap
  }
  return true;
}

const Eigen::MatrixXd& RobotModel::mass_matrix() const noexcept {
  Implementation& self = *implementation_;
  if (!self.mass_matrix_fresh) {
    pinocchio::crba(self.model, self.data, self.q);
    self.mass_matrix = self.data.M;
    self.mass_matrix.triangularView<Eigen::StrictlyLower>() = self.mass_matrix.transpose().triangularView<Eigen::StrictlyLower>();
    self.mass_matrix_fresh = true;
  }
  return self.mass_matrix;
}

const Eigen::VectorXd& RobotModel::gravity() const noexcept {
  Implementation& self = *implementation_;
  if (!self.gravity_fresh) {
    self.gravity = pinocchio::computeGeneralizedGravity(self.model, self.data, self.q);
    self.gravity_fresh = true;
  }
  return self.gravity;
}

const Eigen::VectorXd& RobotModel::nonlinear_effects() const noexcept {
  Implementation& self = *implementation_;
  if (!self.nonlinear_effects_fresh) {
    self.nonlinear_effects = pinocchio::nonLinearEffects(self.model, self.data, self.q, self.dq);
    self.nonlinear_effects_fresh = true;
  }
  return self.nonlinear_effects;
}

}  // namespace agonist

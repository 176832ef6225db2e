// The compositions' code that instantiates the core projectors (compositions.hpp): the sized
// projector's three NullspaceProjector sizes and the hierarchy's successive projector, compiled
// once here rather than in every file that includes the header.
#include "agonist/arm/compositions.hpp"

#include <algorithm>
#include <string>
#include <utility>

namespace agonist {

namespace detail {

SizedProjector::SizedProjector(Eigen::Index rows, Eigen::Index joints, const ProjectionOptions& options)
    : projector_(std::in_place_index<2>, rows, joints, options) {
  if (joints == 7 && rows == 6) projector_.emplace<0>(rows, joints, options);
  if (joints == 7 && rows == 3) projector_.emplace<1>(rows, joints, options);
}

void SizedProjector::set_no_weighting() noexcept {
  std::visit([](auto& p) { p.set_no_weighting(); }, projector_);
}

void SizedProjector::set_weighting(const Eigen::MatrixXd& weighting) {
  std::visit([&](auto& p) { p.set_weighting(weighting); }, projector_);
}

void SizedProjector::update(const Eigen::MatrixXd& jacobian) noexcept {
  std::visit([&](auto& p) { p.update(jacobian); }, projector_);
}

void SizedProjector::update(const Eigen::MatrixXd& jacobian, const Eigen::MatrixXd& weighting) noexcept {
  std::visit([&](auto& p) { p.update(jacobian, weighting); }, projector_);
}

void SizedProjector::project(const Eigen::VectorXd& primary, const Eigen::VectorXd& secondary,
                             Eigen::VectorXd& out) const noexcept {
  std::visit(
      [&](const auto& p) {
        out = primary;
        out.noalias() += p.nullspace() * secondary;
      },
      projector_);
}

bool SizedProjector::fault() const noexcept {
  return std::visit([](const auto& p) { return p.fault(); }, projector_);
}

void SizedProjector::clear_fault() noexcept {
  std::visit([](auto& p) { p.clear_fault(); }, projector_);
}

Eigen::MatrixXd SizedProjector::nullspace() const {
  return std::visit([](const auto& p) { return Eigen::MatrixXd(p.nullspace()); }, projector_);
}

Eigen::MatrixXd SizedProjector::generalized_inverse_transpose() const {
  return std::visit([](const auto& p) { return Eigen::MatrixXd(p.generalized_inverse_transpose()); }, projector_);
}

double SizedProjector::conditioning() const noexcept {
  return std::visit([](const auto& p) { return p.conditioning(); }, projector_);
}

bool SizedProjector::conditioning_is_estimate() const noexcept {
  return std::visit([](const auto& p) { return p.conditioning_is_estimate(); }, projector_);
}

double SizedProjector::damping() const noexcept {
  return std::visit([](const auto& p) { return p.damping(); }, projector_);
}

}  // namespace detail

Hierarchy::Hierarchy(std::vector<std::vector<TaskPtr>> upper_levels, std::vector<NodePtr> last_level,
                     Weighting weighting, const Eigen::MatrixXd& matrix, bool gravity_compensation,
                     const ProjectionOptions& options)
    : Projected("hierarchy", flattened(upper_levels, last_level), stacked(upper_levels),
                SuccessiveProjector(level_rows(upper_levels), joints_of(last_level), options), weighting, matrix,
                gravity_compensation) {
  for (const auto& level : upper_levels) {
    detail::require_parts(detail::as_nodes(level), "Hierarchy", "level");
    level_sizes_.push_back(level.size());
  }
  detail::require_parts(last_level, "Hierarchy", "last level");
  level_sizes_.push_back(last_level.size());
  detail::require_parts(parts_, "Hierarchy", "levels");
  if (stacked_.rows() > joints())
    detail::throw_config_error("Hierarchy", "stacked task rows of the levels above the last",
                               "<= joints (" + std::to_string(joints()) + ")", static_cast<double>(stacked_.rows()));
  level_torques_ = Eigen::MatrixXd::Zero(joints(), static_cast<Eigen::Index>(level_sizes_.size()));
}

void Hierarchy::update(const TickContext& context) noexcept {
  update_parts(context);
  update_projector(context);
  level_torques_.setZero();
  std::size_t part = 0;
  for (std::size_t level = 0; level < level_sizes_.size(); ++level)
    for (std::size_t i = 0; i < level_sizes_[level]; ++i)
      level_torques_.col(static_cast<Eigen::Index>(level)) += parts_[part++]->torque();
  torque_ = projector_.torque(level_torques_);
  add_gravity(context);
}

std::vector<NodePtr> Hierarchy::flattened(const std::vector<std::vector<TaskPtr>>& upper,
                                          const std::vector<NodePtr>& last) {
  std::vector<NodePtr> parts;
  for (const auto& level : upper) parts.insert(parts.end(), level.begin(), level.end());
  parts.insert(parts.end(), last.begin(), last.end());
  return parts;
}

std::vector<TaskPtr> Hierarchy::stacked(const std::vector<std::vector<TaskPtr>>& upper) {
  std::vector<TaskPtr> tasks;
  for (const auto& level : upper) tasks.insert(tasks.end(), level.begin(), level.end());
  return tasks;
}

std::vector<Eigen::Index> Hierarchy::level_rows(const std::vector<std::vector<TaskPtr>>& upper) {
  if (upper.empty()) throw ConfigError("Hierarchy: needs at least 2 levels, got 1");
  std::vector<Eigen::Index> rows;
  for (const auto& level : upper) rows.push_back(std::max<Eigen::Index>(detail::stacked_rows(level), 1));
  return rows;
}

Eigen::Index Hierarchy::joints_of(const std::vector<NodePtr>& last) {
  return last.empty() || !last.front() ? 1 : last.front()->joints();
}

}  // namespace agonist

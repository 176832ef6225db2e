// agonist control tree: a task whose Jacobian and force come from outside the tree's own laws
// (a subclass's evaluate()): the base of the tasks written in Python (agonist.control.Task).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "agonist/errors.hpp"
#include "agonist/fault.hpp"
#include "agonist/arm/tasks.hpp"

namespace agonist {

/// Each tick the tree calls evaluate(), which returns (J, h) at the model's current state, and
/// the task's torque is J^T h. An exception, a wrong size or a non-finite entry gives zero torque
/// and law_fault (the Python side re-raises the exception after the tick). evaluate() may
/// allocate and may throw, so an ExternalTask is not real-time unless its evaluate() is.
class ExternalTask : public Task {
 public:
  /// `rows` controlled coordinates on `joints` joints (both > 0; ConfigError otherwise).
  ExternalTask(std::string name, Eigen::Index rows, Eigen::Index joints)
      : Task(std::move(name), checked_count(rows, "rows"), checked_count(joints, "joints")),
        wrench_(Eigen::VectorXd::Zero(rows)) {}

  /// (J, h): the Jacobian (rows x joints) and the task-space force of this tick.
  virtual std::pair<Eigen::MatrixXd, Eigen::VectorXd> evaluate() = 0;

  void update(const TickContext&) noexcept override {
    failed_ = true;
    torque_.setZero();
    try {
      auto [jacobian, wrench] = evaluate();
      if (jacobian.rows() != jacobian_.rows() || jacobian.cols() != jacobian_.cols() || wrench.size() != wrench_.size() ||
          !jacobian.allFinite() || !wrench.allFinite())
        return;
      jacobian_ = jacobian;
      wrench_ = wrench;
    } catch (...) {
      return;
    }
    failed_ = false;
    torque_.noalias() = jacobian_.transpose() * wrench_;
  }
  FaultReason fault() const noexcept override { return failed_ ? FaultReason::law_fault : FaultReason::none; }
  void reset() noexcept override {
    failed_ = false;
    torque_.setZero();
  }
  double stored_energy() const noexcept override { return 0.0; }
  std::vector<TelemetryField> telemetry_fields() const override { return {{"wrench", wrench_.size()}}; }
  void write_telemetry(double* out) const noexcept override { Eigen::VectorXd::Map(out, wrench_.size()) = wrench_; }

 private:
  static Eigen::Index checked_count(Eigen::Index value, const char* field) {
    if (value <= 0) detail::throw_config_error("Task", field, "> 0", static_cast<double>(value));
    return value;
  }
  Eigen::VectorXd wrench_;
  bool failed_ = false;
};

}  // namespace agonist

// agonist: the checks of the parameters given to constructors and setters, in one place for the
// core headers, the model layer and the bindings. Each throws ConfigError with a message that
// names the owner, the field and the value (errors.hpp builds it), e.g.
// "OutputStage: period [s] must be finite and > 0, got 0". They run where a parameter is given,
// never inside a per-tick call (those report a fault instead of throwing).
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "agonist/errors.hpp"

namespace agonist::detail {

inline void require_finite(const std::string& owner, const std::string& field, double value) {
  if (!std::isfinite(value)) throw_config_error(owner, field, "finite", value);
}

/// A finite value > 0.
inline void require_positive(const std::string& owner, const std::string& field, double value) {
  if (!std::isfinite(value) || value <= 0.0) throw_config_error(owner, field, "finite and > 0", value);
}

/// A finite value >= 0.
inline void require_non_negative(const std::string& owner, const std::string& field, double value) {
  if (!std::isfinite(value) || value < 0.0) throw_config_error(owner, field, "finite and >= 0", value);
}

/// `got` entries where `expected` are needed.
inline void require_size(const std::string& owner, const std::string& field, long expected, long got) {
  if (expected != got) throw_size_error(owner, field, expected, got);
}

/// Every entry of a vector or matrix finite; the error names the first that is not, by index
/// ("q[3]", "stiffness (K)[0, 1]").
template <typename Derived>
void require_finite_entries(const std::string& owner, const std::string& field,
                            const Eigen::DenseBase<Derived>& values) {
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      const double value = values.coeff(i, j);
      if (std::isfinite(value)) continue;
      const std::string index = values.cols() == 1 ? std::to_string(i) : std::to_string(i) + ", " + std::to_string(j);
      throw_config_error(owner, field + "[" + index + "]", "finite", value);
    }
  }
}

/// How a symmetric matrix's smallest eigenvalue is bounded.
enum class Definiteness { semidefinite, definite };

/// A square, finite, symmetric matrix (|M - M^T| within 1e-12 relative) that is positive
/// semidefinite (smallest eigenvalue >= -1e-12 relative) or positive definite (> 0): a
/// stiffness, a damping, a weighting.
template <typename Matrix>
void require_symmetric_positive(const std::string& owner, const std::string& field, const Matrix& matrix,
                                Definiteness definiteness) {
  if (matrix.rows() != matrix.cols() || matrix.rows() == 0)
    throw_size_error(owner, field + " columns", matrix.rows(), matrix.cols());
  require_finite_entries(owner, field, matrix);
  const double scale = 1.0 + matrix.cwiseAbs().maxCoeff();
  const double asymmetry = (matrix - matrix.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-12 * scale) throw_config_error(owner, field, "symmetric (largest |M - M^T| entry)", asymmetry);
  using Square = Eigen::Matrix<double, Matrix::RowsAtCompileTime, Matrix::ColsAtCompileTime>;
  const double smallest = Eigen::SelfAdjointEigenSolver<Square>(Square(matrix)).eigenvalues().minCoeff();
  if (definiteness == Definiteness::definite && !(smallest > 0.0))
    throw_config_error(owner, field, "positive definite (smallest eigenvalue)", smallest);
  if (definiteness == Definiteness::semidefinite && smallest < -1e-12 * scale)
    throw_config_error(owner, field, "positive semidefinite (smallest eigenvalue)", smallest);
}

}  // namespace agonist::detail

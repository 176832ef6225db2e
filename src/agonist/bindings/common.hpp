// agonist._core bindings: what every bindings file shares (array conversion, size checks, the
// names of the core's enums). No logic lives in the bindings beyond argument conversion, size
// checks and the Python-facing names.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "agonist/agonist.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace agonist::bindings {

using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
using VectorRef = Eigen::Ref<const VectorX>;
using DoubleArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using NumpyArray = nb::ndarray<nb::numpy, double>;
using Fic = FractalImpedance<Eigen::Dynamic>;
using Impedance = LinearImpedance<Eigen::Dynamic>;
using Projector = NullspaceProjector<Eigen::Dynamic, Eigen::Dynamic>;
using MatrixRef = Eigen::Ref<const MatrixX>;

/// Applies f elementwise to an array of any shape, returning a new NumPy array of that shape.
template <typename Function>
inline NumpyArray map_array(const DoubleArray& input, Function f) {
  const std::size_t count = input.size();
  auto* output = new double[count];
  for (std::size_t i = 0; i < count; ++i) output[i] = f(input.data()[i]);
  nb::capsule owner(output, [](void* data) noexcept { delete[] static_cast<double*>(data); });
  std::vector<std::size_t> shape(input.ndim());
  for (std::size_t axis = 0; axis < input.ndim(); ++axis) shape[axis] = input.shape(axis);
  return NumpyArray(output, input.ndim(), shape.data(), owner);
}

inline void require_size(const char* owner, const char* field, Eigen::Index expected, Eigen::Index got) {
  if (expected != got) detail::throw_size_error(owner, field, expected, got);
}

/// Any array-like (sequence, scalar, array of another dtype) as a float64 NumPy array.
inline nb::object as_float_array(nb::handle values) {
  return nb::module_::import_("numpy").attr("asarray")(values, "dtype"_a = "float64");
}

/// Any array-like flattened to a vector (a scalar gives one entry).
inline VectorX to_vector(nb::handle values) {
  return nb::cast<VectorX>(as_float_array(values).attr("reshape")(-1));
}

/// A square matrix from a 1-D array-like (its diagonal) or a 2-D one.
inline MatrixX to_matrix(nb::handle values, const char* field) {
  nb::object array = as_float_array(values);
  const auto ndim = nb::cast<std::size_t>(array.attr("ndim"));
  if (ndim == 1) return nb::cast<VectorX>(array).asDiagonal();
  if (ndim == 2) return nb::cast<MatrixX>(array);
  throw ConfigError(std::string("LinearImpedance: ") + field + " must be a 1-D diagonal or a 2-D matrix, got " +
                    std::to_string(ndim) + " dimensions");
}

inline ConvergenceRule parse_rule(nb::handle value) {
  if (nb::isinstance<ConvergenceRule>(value)) return nb::cast<ConvergenceRule>(value);
  const std::string rule = nb::isinstance<nb::str>(value) ? nb::cast<std::string>(value) : std::string(nb::str(value).c_str());
  if (rule == "antagonist") return ConvergenceRule::antagonist;
  if (rule == "original") return ConvergenceRule::original;
  throw ConfigError("FractalImpedance: rule must be 'antagonist' or 'original', got '" + rule + "'");
}

inline const char* rule_name(ConvergenceRule rule) {
  return rule == ConvergenceRule::original ? "original" : "antagonist";
}

inline OrientationError parse_orientation(nb::handle value) {
  if (nb::isinstance<OrientationError>(value)) return nb::cast<OrientationError>(value);
  const std::string mode = nb::isinstance<nb::str>(value) ? nb::cast<std::string>(value) : std::string(nb::str(value).c_str());
  if (mode == "rotation_vector") return OrientationError::rotation_vector;
  if (mode == "euler_xyz") return OrientationError::euler_xyz;
  throw ConfigError("orientation: mode must be 'rotation_vector' or 'euler_xyz', got '" + mode + "'");
}

inline RestPhase parse_rest_phase(nb::handle value) {
  if (nb::isinstance<RestPhase>(value)) return nb::cast<RestPhase>(value);
  const std::string phase = nb::isinstance<nb::str>(value) ? nb::cast<std::string>(value) : std::string(nb::str(value).c_str());
  if (phase == "diverging") return RestPhase::diverging;
  if (phase == "unchanged") return RestPhase::unchanged;
  throw ConfigError("FractalImpedance: rest_phase must be 'diverging' or 'unchanged', got '" + phase + "'");
}

inline const char* rest_phase_name(RestPhase phase) {
  return phase == RestPhase::unchanged ? "unchanged" : "diverging";
}

}  // namespace agonist::bindings

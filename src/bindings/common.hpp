// agonist._core bindings: what every bindings file shares (array conversion, the names of the
// core's enums; the checks are the core's own, include/agonist/validation.hpp). No logic lives in
// the bindings beyond argument conversion, size checks and the Python-facing names.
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

using detail::require_size;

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

/// A per-tick vector argument (q, dq, ...) as contiguous doubles of `size` entries: a float64
/// NumPy vector of that size is read in place (the per-tick case, no copy, no Python call); any
/// other array-like is converted as numpy.asarray(values, float64).reshape(-1), kept alive here.
/// A wrong size raises ConfigError naming owner, field, the size expected and the size given.
class VectorArgument {
 public:
  VectorArgument(nb::handle values, Eigen::Index size, const char* owner, const char* field) {
    if (!nb::try_cast(values, array_, /*convert=*/false)) {
      converted_ = as_float_array(values).attr("reshape")(-1);
      array_ = nb::cast<Contiguous>(converted_);
    }
    require_size(owner, field, size, static_cast<Eigen::Index>(array_.shape(0)));
  }
  Eigen::Map<const VectorX> map() const noexcept {
    return {array_.data(), static_cast<Eigen::Index>(array_.shape(0))};
  }

 private:
  using Contiguous = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  nb::object converted_;
  Contiguous array_;
};

/// A new NumPy vector holding a copy of `vector`. Cheaper than returning an Eigen vector by
/// value, whose conversion costs about three times as much per call (nanobind 3.1).
inline NumpyArray fresh_array(const VectorX& vector) {
  auto* copy = new double[static_cast<std::size_t>(vector.size())];
  VectorX::Map(copy, vector.size()) = vector;
  nb::capsule owner(copy, [](void* data) noexcept { delete[] static_cast<double*>(data); });
  const std::size_t shape[1] = {static_cast<std::size_t>(vector.size())};
  return NumpyArray(copy, 1, shape, owner);
}

/// An enum bound to Python, from itself or its name; a ConfigError naming `owner`, `field`, the
/// names and the value otherwise. The names are the bound enum's own, so they cannot drift.
template <typename Enum>
Enum parse_enum(nb::handle value, const char* owner, const char* field) {
  if (nb::isinstance<Enum>(value)) return nb::cast<Enum>(value);
  const nb::object members = nb::type<Enum>().attr("__members__");
  if (nb::isinstance<nb::str>(value) && nb::cast<bool>(members.attr("__contains__")(value)))
    return nb::cast<Enum>(members[value]);
  throw ConfigError(std::string(owner) + ": " + field + " must be one of " +
                    nb::cast<std::string>(nb::str(", ").attr("join")(members)) + ", got '" + nb::str(value).c_str() + "'");
}

/// The bound enum's name of a value ("original", "diverging", ...).
template <typename Enum>
std::string enum_name(Enum value) {
  return nb::cast<std::string>(nb::cast(value).attr("name"));
}

inline ConvergenceRule parse_rule(nb::handle value) {
  return parse_enum<ConvergenceRule>(value, "FractalImpedance", "rule");
}

inline RestPhase parse_rest_phase(nb::handle value) {
  return parse_enum<RestPhase>(value, "FractalImpedance", "rest_phase");
}

inline OrientationError parse_orientation(nb::handle value) {
  return parse_enum<OrientationError>(value, "orientation", "mode");
}

}  // namespace agonist::bindings

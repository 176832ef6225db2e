// The one place of the C++ parameter checks (validation.hpp): what each accepts and refuses, and
// that every refusal names the owner, the field and the value.
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "test_support.hpp"

#include "agonist/validation.hpp"

namespace {

using agonist_test::expect_config_error;
namespace detail = agonist::detail;

using agonist_test::kInf;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(Validation, ScalarsInTheirRangePassAndOthersAreNamed) {
  EXPECT_NO_THROW(detail::require_finite("Owner", "x", -1e300));
  EXPECT_NO_THROW(detail::require_non_negative("Owner", "x", 0.0));
  EXPECT_NO_THROW(detail::require_positive("Owner", "x", 1e-300));
  expect_config_error([] { detail::require_finite("Owner", "x", kInf); }, "Owner: x must be finite, got inf");
  expect_config_error([] { detail::require_non_negative("Owner", "x [s]", -0.5); },
                      "Owner: x [s] must be finite and >= 0, got -0.5");
  expect_config_error([] { detail::require_non_negative("Owner", "x", kNaN); }, "x must be finite and >= 0, got nan");
  expect_config_error([] { detail::require_positive("Owner", "period (T)", 0.0); },
                      "Owner: period (T) must be finite and > 0, got 0");
  expect_config_error([] { detail::require_positive("Owner", "x", -kInf); }, "got -inf");
}

TEST(Validation, SizesAndEntriesAreNamedByIndex) {
  EXPECT_NO_THROW(detail::require_size("Owner", "q", 7, 7));
  expect_config_error([] { detail::require_size("Owner", "q", 7, 6); }, "Owner: q must have 7 entries, got 6");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(4);
  EXPECT_NO_THROW(detail::require_finite_entries("Owner", "q", q));
  q[2] = kNaN;
  expect_config_error([&] { detail::require_finite_entries("Owner", "q", q); }, "Owner: q[2] must be finite, got nan");
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(1, 2) = kInf;
  expect_config_error([&] { detail::require_finite_entries("Owner", "M", m); },
                      "Owner: M[1, 2] must be finite, got inf");
}

TEST(Validation, RandomSymmetricPositiveMatricesPassAndPerturbedOnesAreRefused) {
  std::mt19937 generator(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd a(5, 5);
    for (Eigen::Index k = 0; k < a.size(); ++k) a.data()[k] = normal(generator);
    const Eigen::MatrixXd definite = a * a.transpose() + 1e-3 * Eigen::MatrixXd::Identity(5, 5);
    EXPECT_NO_THROW(detail::require_symmetric_positive("Owner", "W", definite, detail::Definiteness::definite));
    const Eigen::MatrixXd semidefinite = a.leftCols(3) * a.leftCols(3).transpose();  // rank 3
    EXPECT_NO_THROW(
        detail::require_symmetric_positive("Owner", "K", semidefinite, detail::Definiteness::semidefinite));
    const Eigen::MatrixXd indefinite = semidefinite - 1e-6 * Eigen::MatrixXd::Identity(5, 5);
    expect_config_error(
        [&] { detail::require_symmetric_positive("Owner", "W", indefinite, detail::Definiteness::definite); },
        "Owner: W must be positive definite (smallest eigenvalue)");
    const Eigen::MatrixXd negative = -definite;
    expect_config_error(
        [&] { detail::require_symmetric_positive("Owner", "K", negative, detail::Definiteness::semidefinite); },
        "Owner: K must be positive semidefinite (smallest eigenvalue)");
    Eigen::MatrixXd skewed = definite;
    skewed(0, 4) += 1e-3 * (1.0 + definite.cwiseAbs().maxCoeff());
    expect_config_error(
        [&] { detail::require_symmetric_positive("Owner", "K", skewed, detail::Definiteness::semidefinite); },
        "Owner: K must be symmetric (largest |M - M^T| entry)");
  }
  const Eigen::MatrixXd wide = Eigen::MatrixXd::Zero(2, 3);
  expect_config_error(
      [&] { detail::require_symmetric_positive("Owner", "K", wide, detail::Definiteness::semidefinite); },
      "Owner: K columns must have 2 entries, got 3");
}

}  // namespace

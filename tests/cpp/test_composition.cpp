// Identities of the compositions (SPEC 4): superposition is the sum of J^T h; for every
// weighting (J#)^T N = 0 and N N = N; with W = M, J M^-1 N = 0; W^-1 = 0 gives N = I; the
// damped inverse stays finite at singular Jacobians; successive projection protects every
// higher level. The fast path (Cholesky, 1-norm condition number) gives the projector of the
// eigen path wherever it runs and hands near-singular task matrices to the damped eigen path.
// A per-tick W (triangular solves with its Cholesky factor) gives the explicit formula's N.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include <gtest/gtest.h>

#include "test_support.hpp"

#include "agonist/projection.hpp"

namespace {

using agonist_test::expect_config_error;
using agonist::NullspaceProjector;
using agonist::SuccessiveProjector;
using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd random_matrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols) {
  std::normal_distribution<double> normal;
  MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

/// A random rows x cols matrix of full row rank with singular values in [0.5, 2].
MatrixXd random_jacobian(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols) {
  const MatrixXd u = random_matrix(rng, rows, rows).householderQr().householderQ();
  const MatrixXd v = random_matrix(rng, cols, cols).householderQr().householderQ();
  std::uniform_real_distribution<double> singular(0.5, 2.0);
  MatrixXd s = MatrixXd::Zero(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) s(i, i) = singular(rng);
  return u * s * v.transpose();
}

/// A random symmetric positive definite matrix with eigenvalues in [0.05, 5] times `scale`.
MatrixXd random_spd(std::mt19937& rng, Eigen::Index n, double scale = 1.0) {
  const MatrixXd q = random_matrix(rng, n, n).householderQr().householderQ();
  std::uniform_real_distribution<double> eigenvalue(0.05, 5.0);
  VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d[i] = scale * eigenvalue(rng);
  return q * d.asDiagonal() * q.transpose();
}

/// A random mass-matrix-like W: symmetric positive definite, largest eigenvalue in [1, 4] (kg m^2)
/// and eigenvalues spread log-uniformly down to largest / `conditioning`.
MatrixXd random_mass_matrix(std::mt19937& rng, Eigen::Index n, double conditioning) {
  const MatrixXd q = random_matrix(rng, n, n).householderQr().householderQ();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double largest = 1.0 + 3.0 * unit(rng);
  VectorXd d(n);
  d[0] = largest;
  d[n - 1] = largest / conditioning;
  for (Eigen::Index i = 1; i + 1 < n; ++i) d[i] = largest * std::pow(conditioning, -unit(rng));
  return q * d.asDiagonal() * q.transpose();
}

/// J with rows `a` and `b` at a small angle: J(b) = J(a) + tilt * (a random row).
MatrixXd nearly_parallel_rows(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols, Eigen::Index a,
                              Eigen::Index b, double tilt) {
  MatrixXd j = random_jacobian(rng, rows, cols);
  j.row(b) = j.row(a) + tilt * random_matrix(rng, 1, cols);
  return j;
}

double max_abs_difference(const MatrixXd& a, const MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

agonist::ProjectionOptions eigen_path_only() {
  agonist::ProjectionOptions options;
  options.fast_path = false;
  return options;
}

/// Compares both paths on random J (singular values in [0.5, 2]) with the constant W = I and a
/// per-tick mass-like W of conditioning up to 1e4, and returns the largest |N_fast - N_eigen|.
/// kappa_2 <= kappa_1 <= rows kappa_2, so the fast path must run whenever the eigen path's
/// kappa_2 < 1 / (2 rows epsilon), and wherever it runs the eigen path needs no damping.
template <int Rows, int Joints>
double compare_paths(std::mt19937& rng, Eigen::Index rows, Eigen::Index joints) {
  SCOPED_TRACE(std::to_string(rows) + "x" + std::to_string(joints) +
               (Rows == Eigen::Dynamic ? " dynamic" : " fixed"));
  std::uniform_real_distribution<double> log_conditioning(0.0, 4.0);
  const double epsilon = agonist::ProjectionOptions{}.singular_threshold;
  const double certain_fast = 1.0 / (2.0 * static_cast<double>(rows) * epsilon);
  double largest_difference = 0.0;
  int trials = 0, fast_runs = 0;
  const auto check = [&](const NullspaceProjector<Rows, Joints>& fast, const MatrixXd& n_fast,
                         const NullspaceProjector<Rows, Joints>& eigen, const MatrixXd& n_eigen,
                         const std::string& weighting) {
    SCOPED_TRACE(weighting);
    ++trials;
    EXPECT_FALSE(fast.fault());
    EXPECT_FALSE(eigen.fault());
    EXPECT_FALSE(eigen.conditioning_is_estimate());
    const double kappa_2 = eigen.conditioning();
    if (kappa_2 < certain_fast) {
      EXPECT_TRUE(fast.conditioning_is_estimate()) << "kappa_2 = " << kappa_2;
    }
    if (!fast.conditioning_is_estimate()) return;
    ++fast_runs;
    EXPECT_EQ(eigen.damping(), 0.0) << "the fast path ran where the eigen path damps";
    EXPECT_EQ(fast.damping(), 0.0);
    const double kappa_1 = fast.conditioning();
    EXPECT_GE(kappa_1, kappa_2 * (1.0 - 1e-9)) << "kappa_2 <= kappa_1";
    EXPECT_LE(kappa_1, static_cast<double>(rows) * kappa_2 * (1.0 + 1e-9)) << "kappa_1 <= rows kappa_2";
    const double difference = max_abs_difference(n_fast, n_eigen);
    EXPECT_LT(difference, 1e-9) << "kappa_2 = " << kappa_2;
    EXPECT_LT(max_abs_difference(fast.generalized_inverse_transpose(), eigen.generalized_inverse_transpose()), 1e-9);
    largest_difference = std::max(largest_difference, difference);
  };
  for (int trial = 0; trial < 100; ++trial) {
    const MatrixXd j = random_jacobian(rng, rows, joints);
    const MatrixXd mass = random_mass_matrix(rng, joints, std::pow(10.0, log_conditioning(rng)));
    NullspaceProjector<Rows, Joints> fast(rows, joints), eigen(rows, joints, eigen_path_only());
    const MatrixXd n_identity_fast = fast.update(j), n_identity_eigen = eigen.update(j);
    check(fast, n_identity_fast, eigen, n_identity_eigen, "W = I");
    const MatrixXd n_mass_fast = fast.update(j, mass), n_mass_eigen = eigen.update(j, mass);
    check(fast, n_mass_fast, eigen, n_mass_eigen, "W = M");
  }
  EXPECT_GT(fast_runs, trials * 3 / 4) << "most of these J and W are far from singular";
  return largest_difference;
}

/// The explicit formula N = I - J^T (J W^-1 J^T)^-1 J W^-1, by dense inverses.
MatrixXd explicit_nullspace(const MatrixXd& j, const MatrixXd& w) {
  const MatrixXd w_inverse = w.inverse();
  return MatrixXd::Identity(j.cols(), j.cols()) - j.transpose() * (j * w_inverse * j.transpose()).inverse() * j * w_inverse;
}

template <int Size>
void check_small_cholesky(std::mt19937& rng, Eigen::Index size) {
  SCOPED_TRACE(std::to_string(size) + (Size == Eigen::Dynamic ? " dynamic" : " fixed"));
  using Matrix = Eigen::Matrix<double, Size, Size>;
  agonist::detail::SmallCholesky<Size> cholesky(size);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix a = random_mass_matrix(rng, size, 1e4);
    ASSERT_TRUE(cholesky.compute(a));
    const Matrix lower = cholesky.factor().template triangularView<Eigen::Lower>();
    EXPECT_LT((lower * lower.transpose() - a).norm(), 1e-12 * a.norm()) << "L L^T = A";
    const Matrix eigen_lower = Eigen::LLT<MatrixXd>(a).matrixL();
    EXPECT_LT((lower - eigen_lower).norm(), 1e-9 * eigen_lower.norm()) << "the factor of Eigen::LLT";
    const MatrixXd x = random_matrix(rng, 5, size);
    MatrixXd solved = x;
    cholesky.solve_right_transposed(solved);
    EXPECT_LT((solved * lower.transpose() - x).norm(), 1e-9 * x.norm()) << "X L^-T L^T = X";
    solved = x;
    cholesky.solve_right(solved);
    EXPECT_LT((solved * lower - x).norm(), 1e-9 * x.norm()) << "X L^-1 L = X";
    Matrix inverse(size, size);
    cholesky.inverse(inverse);
    EXPECT_LT((inverse * a - Matrix::Identity(size, size)).norm(), 1e-9) << "A^-1 A = I";
    EXPECT_LT((inverse - inverse.transpose()).norm(), 1e-9 * inverse.norm()) << "A^-1 symmetric";
  }
  Matrix indefinite = Matrix::Identity(size, size);
  indefinite(size - 1, size - 1) = -1.0;
  EXPECT_FALSE(cholesky.compute(indefinite));
  EXPECT_FALSE(cholesky.compute(Matrix(Matrix::Zero(size, size))));
  Matrix not_finite = Matrix::Identity(size, size);
  not_finite(size - 1, 0) = std::nan("");
  EXPECT_FALSE(cholesky.compute(not_finite));
  not_finite(size - 1, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(cholesky.compute(not_finite));
}

TEST(SmallCholesky, FactorSolvesAndInverseMatchTheirDefinitions) {
  std::mt19937 rng(12);
  check_small_cholesky<7>(rng, 7);
  check_small_cholesky<6>(rng, 6);
  check_small_cholesky<3>(rng, 3);
  check_small_cholesky<Eigen::Dynamic>(rng, 9);
  check_small_cholesky<Eigen::Dynamic>(rng, 1);
}

/// A per-tick W (two triangular solves with its factor, W^-1 never formed) against the explicit
/// formula and against the same W stored as a constant weighting (W^-1 formed once).
template <int Rows, int Joints>
void check_per_tick_weighting(std::mt19937& rng, Eigen::Index rows, Eigen::Index joints) {
  SCOPED_TRACE(std::to_string(rows) + "x" + std::to_string(joints) + (Rows == Eigen::Dynamic ? " dynamic" : " fixed"));
  std::uniform_real_distribution<double> log_conditioning(0.0, 4.0);
  for (int trial = 0; trial < 50; ++trial) {
    const MatrixXd j = random_jacobian(rng, rows, joints);
    const MatrixXd mass = random_mass_matrix(rng, joints, std::pow(10.0, log_conditioning(rng)));
    NullspaceProjector<Rows, Joints> per_tick(rows, joints), stored(rows, joints);
    stored.set_weighting(mass);
    const MatrixXd n = per_tick.update(j, mass), n_stored = stored.update(j), n_explicit = explicit_nullspace(j, mass);
    ASSERT_FALSE(per_tick.fault());
    EXPECT_LT((n - n_explicit).norm(), 1e-9 * n_explicit.norm()) << "the explicit formula";
    EXPECT_LT((n - n_stored).norm(), 1e-9 * n_stored.norm()) << "the stored weighting";
    EXPECT_LT((per_tick.generalized_inverse_transpose() - stored.generalized_inverse_transpose()).norm(),
              1e-9 * stored.generalized_inverse_transpose().norm());
    const MatrixXd n_identity = per_tick.update(j);
    EXPECT_LT((n_identity - explicit_nullspace(j, MatrixXd::Identity(joints, joints))).norm(), 1e-9 * n_identity.norm())
        << "a per-tick W leaves the stored weighting (here W = I) as it was";
  }
}

TEST(NullspaceProjector, PerTickWeightingMatchesTheExplicitFormula) {
  std::mt19937 rng(13);
  check_per_tick_weighting<6, 7>(rng, 6, 7);
  check_per_tick_weighting<3, 7>(rng, 3, 7);
  check_per_tick_weighting<Eigen::Dynamic, Eigen::Dynamic>(rng, 6, 7);
  check_per_tick_weighting<Eigen::Dynamic, Eigen::Dynamic>(rng, 4, 9);
}

TEST(Superposition, EqualsTheSumOfEachTasksTorque) {
  std::mt19937 rng(1);
  const MatrixXd j1 = random_matrix(rng, 6, 7), j2 = random_matrix(rng, 3, 7);
  const VectorXd h1 = random_matrix(rng, 6, 1), h2 = random_matrix(rng, 3, 1), joint = random_matrix(rng, 7, 1);
  VectorXd tau = joint;
  agonist::superimpose(tau, j1, h1);
  agonist::superimpose(tau, j2, h2);
  EXPECT_LT((tau - (j1.transpose() * h1 + j2.transpose() * h2 + joint)).norm(), 1e-12);
}

TEST(NullspaceProjector, IdentitiesForEveryWeighting) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    for (Eigen::Index rows : {6, 3}) {
      const MatrixXd j = random_jacobian(rng, rows, 7);
      const MatrixXd mass = random_spd(rng, 7, 0.5);
      const VectorXd damping = VectorXd::LinSpaced(7, 0.1, 3.6), stiffness = VectorXd::LinSpaced(7, 1.0, 10.0);
      for (const MatrixXd& w : {MatrixXd(MatrixXd::Identity(7, 7)), mass, MatrixXd(damping.asDiagonal()),
                                MatrixXd(stiffness.asDiagonal())}) {
        NullspaceProjector<> projection(rows, 7);
        projection.set_weighting(w);
        const MatrixXd n = projection.update(j);
        ASSERT_FALSE(projection.fault());
        const MatrixXd jsharp_t = projection.generalized_inverse_transpose();
        const double scale = 1.0 + n.norm();
        EXPECT_LT((jsharp_t * n).norm(), 1e-9 * scale) << "(J#)^T N = 0";
        EXPECT_LT((n * n - n).norm(), 1e-9 * scale) << "N N = N";
        EXPECT_LT((j * w.inverse() * n).norm(), 1e-9 * scale * w.inverse().norm()) << "J W^-1 N = 0";
        EXPECT_LT((jsharp_t * j.transpose() - MatrixXd::Identity(rows, rows)).norm(), 1e-9) << "(J#)^T J^T = I";
        EXPECT_EQ(projection.damping(), 0.0);
      }
      NullspaceProjector<> per_tick(rows, 7);
      const MatrixXd n = per_tick.update(j, mass);
      EXPECT_LT((j * mass.inverse() * n).norm(), 1e-9 * (1.0 + mass.inverse().norm())) << "J M^-1 N = 0";
    }
  }
}

TEST(NullspaceProjector, NoWeightingIsSuperposition) {
  std::mt19937 rng(3);
  NullspaceProjector<6, 7> projection(6, 7);
  projection.set_no_weighting();
  const Eigen::Matrix<double, 6, 7> j = random_matrix(rng, 6, 7);
  EXPECT_EQ((projection.update(j) - Eigen::Matrix<double, 7, 7>::Identity()).norm(), 0.0);
  Eigen::Matrix<double, 7, 1> tau1 = random_matrix(rng, 7, 1), tau2 = random_matrix(rng, 7, 1), out;
  projection.project(tau1, tau2, out);
  EXPECT_LT((out - tau1 - tau2).norm(), 1e-15);
}

TEST(NullspaceProjector, FixedAndDynamicSizesAgree) {
  std::mt19937 rng(4);
  const MatrixXd j = random_matrix(rng, 6, 7), m = random_spd(rng, 7);
  NullspaceProjector<6, 7> fixed(6, 7);
  NullspaceProjector<> dynamic(6, 7);
  EXPECT_LT((fixed.update(j, m) - dynamic.update(j, m)).norm(), 1e-12);
}

TEST(NullspaceProjector, DampedInverseStaysFiniteAtSingularities) {
  std::mt19937 rng(5);
  MatrixXd j = random_matrix(rng, 6, 7);
  j.row(5) = j.row(4);  // rank 5: two task directions coincide
  MatrixXd zero_row = random_matrix(rng, 6, 7);
  zero_row.row(2).setZero();
  for (const MatrixXd& singular : {j, zero_row, MatrixXd(MatrixXd::Zero(6, 7))}) {
    NullspaceProjector<> projection(6, 7);
    const MatrixXd n = projection.update(singular, random_spd(rng, 7));
    EXPECT_TRUE(n.allFinite());
    EXPECT_TRUE(projection.generalized_inverse_transpose().allFinite());
    EXPECT_FALSE(projection.fault());
    EXPECT_GT(projection.conditioning(), 1e8);
    EXPECT_LT(n.norm(), 1e6);
  }
  NullspaceProjector<> near(6, 7);
  near.update(j);
  EXPECT_GT(near.damping(), 0.0);
}

TEST(NullspaceProjector, FastPathMatchesTheEigenPath) {
  std::mt19937 rng(8);
  const double largest_difference = std::max({compare_paths<6, 7>(rng, 6, 7), compare_paths<3, 7>(rng, 3, 7),
                                              compare_paths<Eigen::Dynamic, Eigen::Dynamic>(rng, 6, 7),
                                              compare_paths<Eigen::Dynamic, Eigen::Dynamic>(rng, 3, 7),
                                              compare_paths<Eigen::Dynamic, Eigen::Dynamic>(rng, 4, 9)});
  std::ostringstream observed;
  observed << largest_difference;
  RecordProperty("max_abs_N_fast_minus_N_eigen", observed.str());
}

TEST(NullspaceProjector, FastPathIsAnExactProjector) {
  // kappa_2 of A <= (sigma_max(J) / sigma_min(J))^2 kappa(M) <= 16e3 < 1 / (2 rows epsilon): the
  // fast path is certain.
  std::mt19937 rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    for (Eigen::Index rows : {6, 3}) {
      const MatrixXd j = random_jacobian(rng, rows, 7), mass = random_mass_matrix(rng, 7, 1e3);
      NullspaceProjector<> projection(rows, 7);
      const MatrixXd n = projection.update(j, mass);
      ASSERT_TRUE(projection.conditioning_is_estimate());
      EXPECT_EQ(projection.damping(), 0.0);
      const MatrixXd jsharp_t = projection.generalized_inverse_transpose();
      const double scale = 1.0 + n.norm();
      EXPECT_LT((n * n - n).norm(), 1e-9 * scale) << "N N = N";
      EXPECT_LT((jsharp_t * n).norm(), 1e-9 * scale) << "(J#)^T N = 0";
      EXPECT_LT((jsharp_t * j.transpose() - MatrixXd::Identity(rows, rows)).norm(), 1e-9) << "(J#)^T J^T = I";
      EXPECT_LT((j * mass.inverse() * n).norm(), 1e-9 * scale * mass.inverse().norm()) << "J M^-1 N = 0";
    }
  }
}

TEST(NullspaceProjector, NearlyParallelRowsTakeTheDampedEigenPath) {
  std::mt19937 rng(10);
  for (double tilt : {1e-4, 1e-6, 1e-9}) {
    const MatrixXd j = nearly_parallel_rows(rng, 6, 7, 4, 5, tilt), mass = random_mass_matrix(rng, 7, 1e2);
    NullspaceProjector<6, 7> fixed(6, 7), fixed_eigen(6, 7, eigen_path_only());
    NullspaceProjector<> dynamic(6, 7);
    const MatrixXd n = fixed.update(j, mass);
    EXPECT_FALSE(fixed.conditioning_is_estimate()) << "tilt " << tilt;
    EXPECT_GT(fixed.damping(), 0.0);
    EXPECT_GT(fixed.conditioning(), 1.0 / fixed.options().singular_threshold);
    EXPECT_TRUE(n.allFinite());
    EXPECT_TRUE(fixed.generalized_inverse_transpose().allFinite());
    EXPECT_FALSE(fixed.fault());
    EXPECT_EQ(max_abs_difference(n, fixed_eigen.update(j, mass)), 0.0) << "the fallback is the eigen path itself";
    EXPECT_LT(max_abs_difference(n, dynamic.update(j, mass)), 1e-12);
    EXPECT_FALSE(dynamic.conditioning_is_estimate());
  }
}

TEST(NullspaceProjector, TheFastPathHandsOverBeforeTheDampingStarts) {
  // Tilting two rows together drives kappa_2 of A from about 1e2 to 1e12: the projector starts
  // on the fast path, leaves it once (before the eigen path would damp) and never returns.
  std::mt19937 rng(11);
  const MatrixXd base = random_jacobian(rng, 6, 7), direction = random_matrix(rng, 1, 7);
  const MatrixXd mass = random_mass_matrix(rng, 7, 10.0);
  NullspaceProjector<6, 7> projection(6, 7), eigen(6, 7, eigen_path_only());
  std::vector<bool> fast;
  for (double log_tilt = 0.0; log_tilt >= -6.0; log_tilt -= 0.1) {
    MatrixXd j = base;
    j.row(5) = j.row(4) + std::pow(10.0, log_tilt) * direction;
    const MatrixXd n = projection.update(j, mass), n_eigen = eigen.update(j, mass);
    fast.push_back(projection.conditioning_is_estimate());
    if (fast.back()) {
      EXPECT_EQ(eigen.damping(), 0.0) << "tilt 1e" << log_tilt;
    }
    EXPECT_LT(max_abs_difference(n, n_eigen), 1e-6 * (1.0 + n_eigen.cwiseAbs().maxCoeff())) << "tilt 1e" << log_tilt;
  }
  ASSERT_TRUE(fast.front());
  EXPECT_FALSE(fast.back());
  EXPECT_TRUE(std::is_sorted(fast.rbegin(), fast.rend())) << "one hand-over from the fast to the eigen path";
}

TEST(NullspaceProjector, BadInputsFaultWithNullProjector) {
  std::mt19937 rng(6);
  const MatrixXd j = random_matrix(rng, 6, 7);
  MatrixXd indefinite = MatrixXd::Identity(7, 7);
  indefinite(3, 3) = -1.0;
  NullspaceProjector<> projection(6, 7);
  EXPECT_EQ(projection.update(j, indefinite).norm(), 0.0);
  EXPECT_TRUE(projection.fault());
  projection.clear_fault();
  MatrixXd with_nan = j;
  with_nan(1, 1) = std::nan("");
  EXPECT_EQ(projection.update(with_nan).norm(), 0.0);
  EXPECT_TRUE(projection.fault());
  projection.clear_fault();
  EXPECT_EQ(projection.update(random_matrix(rng, 5, 7)).norm(), 0.0);
  EXPECT_TRUE(projection.fault());
}

TEST(NullspaceProjector, InvalidConfigurationsNameTheField) {
  MatrixXd indefinite = MatrixXd::Identity(7, 7);
  indefinite(0, 0) = -2.0;
  MatrixXd asymmetric = MatrixXd::Identity(7, 7);
  asymmetric(0, 1) = 0.5;
  expect_config_error([&] { NullspaceProjector<>(6, 7).set_weighting(indefinite); }, "weighting (W) must be positive definite");
  expect_config_error([&] { NullspaceProjector<>(6, 7).set_weighting(asymmetric); }, "weighting (W) must be symmetric");
  expect_config_error([&] { NullspaceProjector<>(6, 7).set_weighting(MatrixXd::Identity(6, 6)); }, "weighting (W)");
  expect_config_error([&] { NullspaceProjector<>(8, 7); }, "rows");
  expect_config_error([&] { NullspaceProjector<6, 7>(5, 7); }, "rows");
  agonist::ProjectionOptions options;
  options.singular_threshold = 0.0;
  expect_config_error([&] { NullspaceProjector<>(6, 7, options); }, "singular_threshold");
  options = {};
  options.max_damping = -1.0;
  expect_config_error([&] { NullspaceProjector<>(6, 7, options); }, "max_damping");
}

TEST(SuccessiveProjector, EachLevelIsProtectedFromAllLowerOnes) {
  std::mt19937 rng(7);
  const MatrixXd j1 = random_jacobian(rng, 3, 7), j2 = random_jacobian(rng, 2, 7), mass = random_spd(rng, 7);
  MatrixXd stacked(5, 7);
  stacked << j1, j2;
  SuccessiveProjector hierarchy({3, 2}, 7);
  hierarchy.update(stacked, mass);
  ASSERT_FALSE(hierarchy.fault());
  const MatrixXd torques = random_matrix(rng, 7, 3);
  const VectorXd tau = hierarchy.torque(torques);
  const VectorXd lower_of_1 = tau - torques.col(0);
  const VectorXd lower_of_2 = tau - torques.col(0) - hierarchy.projector(0).nullspace() * torques.col(1);
  const MatrixXd m_inv = mass.inverse();
  EXPECT_LT((j1 * m_inv * lower_of_1).norm(), 1e-9) << "levels 2 and 3 do not accelerate task 1";
  EXPECT_LT((stacked * m_inv * lower_of_2).norm(), 1e-9) << "level 3 accelerates neither task 1 nor 2";
  EXPECT_GT((j2 * m_inv * hierarchy.projector(0).nullspace() * torques.col(1)).norm(), 1e-6)
      << "level 2 still acts on its own task";
  hierarchy.set_no_weighting();
  hierarchy.update(stacked);
  EXPECT_LT((hierarchy.torque(torques) - torques.rowwise().sum()).norm(), 1e-12);
  EXPECT_EQ(hierarchy.torque(MatrixXd::Ones(7, 2)).norm(), 0.0);
  EXPECT_TRUE(hierarchy.fault());
}

TEST(SuccessiveProjector, LevelsTakeTheFastPathWithTheEigenPathsProjectors) {
  // Every prefix of the stacked J keeps its singular values in [0.5, 2], so each level's kappa_2
  // <= 16e3 < 1 / (2 rows epsilon): every level takes the fast path.
  std::mt19937 rng(12);
  const MatrixXd stacked = random_jacobian(rng, 5, 7), mass = random_mass_matrix(rng, 7, 1e3);
  SuccessiveProjector fast({3, 2}, 7), eigen({3, 2}, 7, eigen_path_only());
  fast.update(stacked, mass);
  eigen.update(stacked, mass);
  const MatrixXd torques = random_matrix(rng, 7, 3);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(fast.projector(k).conditioning_is_estimate()) << "level " << k;
    EXPECT_FALSE(eigen.projector(k).conditioning_is_estimate());
    EXPECT_LT(max_abs_difference(fast.projector(k).nullspace(), eigen.projector(k).nullspace()), 1e-9);
  }
  EXPECT_LT(max_abs_difference(fast.torque(torques), eigen.torque(torques)), 1e-9);
}

}  // namespace

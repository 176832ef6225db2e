// The linear spring-damper impedance (paper 002 eqs. 9-10, 14).
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "test_support.hpp"

#include "agonist/impedance.hpp"

namespace {

using agonist_test::expect_config_error;
using agonist::LinearImpedance;

TEST(LinearImpedance, SpringDamperLawAndEnergy) {
  Eigen::Matrix3d k;
  k << 1800, 100, 0, 100, 1800, 0, 0, 0, 2000;
  const Eigen::Matrix3d b = Eigen::Vector3d(43.3, 31.68, 37.19).asDiagonal();
  LinearImpedance<3> impedance(k, b);
  const Eigen::Vector3d e(0.01, -0.02, 0.005), v(0.1, 0.2, -0.3);
  const Eigen::Vector3d h = impedance.update(e, v);
  EXPECT_LT((h - (k * e - b * v)).norm(), 1e-12);
  EXPECT_NEAR(impedance.stored_energy(), 0.5 * e.dot(k * e), 1e-15);
}

TEST(LinearImpedance, DiagonalDynamicMatchesFixed) {
  Eigen::Matrix<double, 7, 1> k, b;
  k << 10, 10, 10, 10, 5, 5, 1;
  b << 2.5, 3.6, 2.1, 2.1, 0.3, 0.2, 0.1;
  auto fixed = LinearImpedance<7>::diagonal(k, b);
  auto dynamic = LinearImpedance<>::diagonal(k, b);
  const Eigen::Matrix<double, 7, 1> e = Eigen::Matrix<double, 7, 1>::LinSpaced(-0.3, 0.4), v = -e;
  EXPECT_EQ((fixed.update(e, v) - dynamic.update(e, v)).norm(), 0.0);
}

TEST(LinearImpedance, NonFiniteOrWrongSizeInputFaultsWithZeroForce) {
  auto impedance = LinearImpedance<>::diagonal(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.1, 0.1, 0.1));
  EXPECT_EQ(impedance.update(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero()).norm(), 0.0);
  EXPECT_TRUE(impedance.fault());
  impedance.clear_fault();
  EXPECT_EQ(impedance.update(Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)).norm(), 0.0);
  EXPECT_TRUE(impedance.fault());
}

TEST(LinearImpedance, InvalidMatricesNameTheField) {
  Eigen::Matrix2d asymmetric, indefinite, with_nan;
  asymmetric << 1, 2, 0, 1;
  indefinite << 1, 0, 0, -1;
  with_nan << 1, 0, 0, std::nan("");
  const Eigen::Matrix2d identity = Eigen::Matrix2d::Identity();
  expect_config_error([&] { LinearImpedance<2>(asymmetric, identity); }, "stiffness (K) must be symmetric");
  expect_config_error([&] { LinearImpedance<2>(indefinite, identity); }, "stiffness (K) must be positive semidefinite");
  expect_config_error([&] { LinearImpedance<2>(identity, indefinite); }, "damping (B) must be positive semidefinite");
  expect_config_error([&] { LinearImpedance<2>(with_nan, identity); }, "stiffness (K)[1, 1] must be finite, got nan");
  expect_config_error([&] { LinearImpedance<>(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(3, 3)); },
                      "damping (B) rows");
  expect_config_error([&] { LinearImpedance<>(Eigen::MatrixXd::Identity(2, 3), Eigen::MatrixXd::Identity(2, 3)); },
                      "stiffness (K) columns");
}

}  // namespace

// Zones (include/agonist/arm/zones.hpp): the shapes' signed distances and their gradients
// against finite differences, the barrier's torque as the negative gradient of its stored energy
// on the LWR 4+, its bound, the damper's sign, keep-in zones, and bad input named.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "agonist/arm/zones.hpp"
#include "test_support.hpp"
#include "tree_fixture.hpp"

namespace {

using agonist::LinkCapsule;
using agonist::TargetProjection;
using agonist::Zone;
using agonist::ZoneBarrier;
using agonist::ZoneBarrierOptions;
using agonist::ZoneShape;
using Eigen::Vector3d;
using Eigen::VectorXd;

Zone zone(ZoneShape shape, const Vector3d& centre, const Vector3d& size, bool keep_in = false) {
  Zone z;
  z.shape = shape;
  z.centre = centre;
  z.size = size;
  z.keep_in = keep_in;
  z.rotation = Eigen::AngleAxisd(0.4, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return z;
}

TEST(Zones, SignedDistancesAndTheirGradientsAgreeWithFiniteDifferences) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Vector3d centre(0.3, -0.1, 0.5);
  for (const Zone& z : {zone(ZoneShape::box, centre, Vector3d(0.1, 0.2, 0.15)),
                        zone(ZoneShape::sphere, centre, Vector3d(0.2, 0, 0)),
                        zone(ZoneShape::cylinder, centre, Vector3d(0.12, 0.25, 0))}) {
    int checked = 0;
    for (int k = 0; k < 400; ++k) {
      const Vector3d point = centre + 0.5 * Vector3d(unit(rng), unit(rng), unit(rng));
      Vector3d gradient, ignored;
      const double distance = z.signed_distance(point, gradient);
      EXPECT_NEAR(gradient.norm(), 1.0, 1e-12);
      Vector3d numeric;
      const double h = 1e-7;
      for (int i = 0; i < 3; ++i)
        numeric[i] = (z.signed_distance(point + h * Vector3d::Unit(i), ignored) -
                      z.signed_distance(point - h * Vector3d::Unit(i), ignored)) / (2 * h);
      if ((numeric - gradient).norm() > 1e-5) {
        // only on the medial axis inside (where two faces are equally near) may they differ
        EXPECT_LT(distance, 0.0) << "outside, the signed distance is smooth";
        continue;
      }
      ++checked;
    }
    EXPECT_GT(checked, 350) << "the gradient is the signed distance's almost everywhere";
  }
  const Zone sphere = zone(ZoneShape::sphere, centre, Vector3d(0.2, 0, 0));
  Vector3d gradient;
  EXPECT_NEAR(sphere.signed_distance(centre + Vector3d(0, 0, 0.5), gradient), 0.3, 1e-12);
  EXPECT_NEAR(sphere.signed_distance(centre, gradient), -0.2, 1e-12);
}

TEST(TargetProjection, KeepOutTargetsEndAtTheMarginAndTargetsAwayFromZonesPass) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Vector3d centre(0.3, -0.1, 0.5);
  const double margin = 0.03;
  for (const Zone& z : {zone(ZoneShape::box, centre, Vector3d(0.1, 0.2, 0.15)),
                        zone(ZoneShape::sphere, centre, Vector3d(0.2, 0, 0)),
                        zone(ZoneShape::cylinder, centre, Vector3d(0.12, 0.25, 0))}) {
    TargetProjection projection({z}, margin, 0.01);
    for (int k = 0; k < 500; ++k) {
      const Vector3d target = centre + 0.4 * Vector3d(unit(rng), unit(rng), unit(rng));
      Vector3d velocity(unit(rng), unit(rng), unit(rng)), gradient;
      const Vector3d projected = projection.project(target, velocity);
      const double before = z.signed_distance(target, gradient);
      if (before >= margin) {
        EXPECT_EQ(projected, target);
        EXPECT_FALSE(projection.active());
        continue;
      }
      EXPECT_TRUE(projection.active());
      EXPECT_NEAR(z.signed_distance(projected, gradient), margin, 1e-9) << "on the surface at the margin";
      if (before > 0.0) {
        EXPECT_NEAR(velocity.dot(gradient), 0.0, 1e-9) << "the velocity slides along it";
      }
      projection.reset();
    }
  }
}

/// A target moving at 0.3 m/s from 1 m off a zone's centre straight towards it, until it reaches
/// the surface: the projected target's velocity as the projection gives it, and by finite
/// differences.
struct Crossing {
  double largest_velocity_step = 0.0;  ///< the largest change of the given velocity between ticks [m/s]
  double largest_mismatch = 0.0;       ///< the largest |given - finite-difference| velocity [m/s]
  double closest = 1.0;                ///< the smallest signed distance of the projected target [m]
};

Crossing approach(const Zone& z, double margin, double blend) {
  TargetProjection projection({z}, margin, 0.01, blend);
  const double dt = 1e-4;
  const Vector3d direction = Vector3d(-1.0, -0.3, -0.2).normalized(), speed = 0.3 * direction;
  Vector3d gradient;
  Vector3d previous_point = Vector3d::Zero(), previous_velocity = Vector3d::Zero();
  Crossing result;
  for (int k = 0; k < 100000; ++k) {
    const Vector3d target = z.centre - direction + speed * (k * dt);  // from 1 m out
    if (z.signed_distance(target, gradient) <= 0.0) break;
    Vector3d velocity = speed;
    const Vector3d point = projection.project(target, velocity);
    result.closest = std::min(result.closest, z.signed_distance(point, gradient));
    if (k > 0) {
      result.largest_velocity_step = std::max(result.largest_velocity_step, (velocity - previous_velocity).norm());
      result.largest_mismatch = std::max(
          result.largest_mismatch, ((point - previous_point) / dt - 0.5 * (velocity + previous_velocity)).norm());
    }
    previous_point = point;
    previous_velocity = velocity;
  }
  return result;
}

TEST(TargetProjection, ABlendMeetsTheMarginWithAContinuousVelocity) {
  const Vector3d centre(0.3, -0.1, 0.5);
  const double margin = 0.06, blend = 0.04;
  for (const Zone& z : {zone(ZoneShape::box, centre, Vector3d(0.1, 0.2, 0.15)),
                        zone(ZoneShape::sphere, centre, Vector3d(0.2, 0, 0)),
                        zone(ZoneShape::cylinder, centre, Vector3d(0.12, 0.25, 0))}) {
    const Crossing hard = approach(z, margin, 0.0), blended = approach(z, margin, blend);
    // hard: the velocity's normal part (0.3 m/s here, or a good part of it) drops in one tick where
    // the target meets the margin; blended: over the blend's 2 w, about 0.3 x 0.03 mm / 80 mm per
    // tick
    EXPECT_GT(hard.largest_velocity_step, 0.05) << "the hard projection turns a corner";
    EXPECT_LT(blended.largest_velocity_step, 0.005) << "the blend turns none";
    EXPECT_LT(blended.largest_mismatch, 0.005) << "the given velocity is the projected target's";
    EXPECT_GE(blended.closest, margin - 1e-9) << "the blend keeps the target at the margin or beyond";
  }
  const Zone box = zone(ZoneShape::box, centre, Vector3d(0.1, 0.2, 0.15));
  agonist_test::expect_config_error([&] { TargetProjection({box}, margin, 0.01, 0.07); }, "blend [m]");
  agonist_test::expect_config_error([&] { TargetProjection({box}, margin, 0.01, -0.01); }, "blend [m]");
}

TEST(TargetProjection, AFaceIsHeldAcrossTheMedialAxisWithHysteresis) {
  Zone cube = zone(ZoneShape::box, Vector3d::Zero(), Vector3d::Constant(0.1));
  cube.rotation.setIdentity();
  const double margin = 0.02, hysteresis = 0.02;
  TargetProjection projection({cube}, margin, hysteresis);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> noise(-0.004, 0.004);
  int switches = 0;
  double last_side = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const double x = -0.09 + 0.18 * k / 400.0 + (k % 2 ? noise(rng) : 0.0);
    Vector3d velocity(0.2, 0, 0);
    const Vector3d projected = projection.project(Vector3d(x, 0.0, 0.0), velocity);
    EXPECT_NEAR(std::abs(projected.x()), 0.1 + margin, 1e-12);
    EXPECT_EQ(velocity.x(), 0.0) << "the normal component is gone";
    const double side = projected.x() > 0.0 ? 1.0 : -1.0;
    if (last_side != 0.0 && side != last_side) {
      ++switches;
      EXPECT_GT(x, hysteresis / 2 - 1e-12) << "held until the other face is nearer by the hysteresis";
    }
    last_side = side;
  }
  EXPECT_EQ(switches, 1) << "the medial axis's noise does not make it jump back and forth";
}

TEST(TargetProjection, KeepInTargetsAreClampedInsideByTheMargin) {
  const Vector3d centre(0.1, 0.2, 0.3);
  Zone cell = zone(ZoneShape::sphere, centre, Vector3d(0.5, 0, 0), true);
  Zone room = zone(ZoneShape::box, centre, Vector3d(0.4, 0.5, 0.6), true);
  TargetProjection projection({cell, room}, 0.05, 0.0);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    Vector3d velocity = Vector3d::Zero(), gradient;
    const Vector3d projected = projection.project(centre + Vector3d(unit(rng), unit(rng), unit(rng)), velocity);
    EXPECT_LE(room.signed_distance(projected, gradient), -0.05 + 1e-12);
    EXPECT_LE(cell.signed_distance(projected, gradient), -0.05 + 1e-9);
  }
  agonist_test::expect_config_error([&] { TargetProjection({cell}, 0.6, 0.0); }, "below keep-in zone");
  agonist_test::expect_config_error([&] { TargetProjection({cell}, 0.1, -1.0); }, "hysteresis [m]");
}

struct ZoneTree : ::testing::Test {
  agonist::testing::TreeFixture f;
  Vector3d elbow;  ///< link4's origin at q0 [m]
  ZoneTree() { elbow = f.model->frame_position(f.model->frame_id("link4")); }
  /// Link 4 and link 5 as capsules along their frames' z, 5 cm thick.
  std::vector<LinkCapsule> capsules() const {
    return {{"link4", Vector3d::Zero(), Vector3d(0, 0, 0.2), 0.05}, {"link5", Vector3d::Zero(), Vector3d(0, 0, 0.2), 0.05}};
  }
  /// A box whose near face is `gap` [m] from the elbow along +x of the world.
  Zone box_beside(double gap) const {
    Zone z = zone(ZoneShape::box, elbow + Vector3d(gap + 0.1, 0, 0), Vector3d(0.1, 0.3, 0.3));
    z.rotation.setIdentity();
    return z;
  }
  double energy(ZoneBarrier& barrier, const VectorXd& q) {
    f.model->update(q, VectorXd::Zero(7));
    barrier.update(agonist::TickContext{*f.model, 0.0, false});
    return barrier.stored_energy();
  }
};

TEST_F(ZoneTree, TheTorqueIsTheNegativeGradientOfTheStoredEnergy) {
  ZoneBarrierOptions options;
  options.margin = 0.1;
  ZoneBarrier barrier(*f.model, capsules(), {box_beside(0.08)}, options);
  const double at_q0 = energy(barrier, f.q0);
  ASSERT_GT(at_q0, 0.0) << "within the margin";
  const VectorXd torque = barrier.torque();
  VectorXd numeric(7);
  const double h = 1e-6;
  for (int i = 0; i < 7; ++i) {
    VectorXd step = VectorXd::Zero(7);
    step[i] = h;
    numeric[i] = -(energy(barrier, f.q0 + step) - energy(barrier, f.q0 - step)) / (2 * h);
  }
  EXPECT_LT((numeric - torque).norm(), 1e-5 * (1.0 + torque.norm())) << numeric.transpose() << "\n" << torque.transpose();
  EXPECT_GT(torque.norm(), 0.0);
}

TEST_F(ZoneTree, TheForceIsBoundedInsideTheZoneAndTheDamperTakesEnergyOut) {
  ZoneBarrierOptions options;
  options.margin = 0.05;
  options.max_force = 30.0;
  ZoneBarrier barrier(*f.model, capsules(), {box_beside(-0.03)}, options);  // the capsules reach into the box
  const VectorXd dq = (VectorXd(7) << 0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.1).finished();
  f.model->update(f.q0, VectorXd::Zero(7));
  barrier.update(agonist::TickContext{*f.model, 0.0, false});
  const VectorXd spring = barrier.torque();
  EXPECT_LT(barrier.clearance().minCoeff(), 0.0);
  EXPECT_LE(barrier.force().cwiseAbs().maxCoeff(), options.max_force * (1 + 1e-12));
  EXPECT_DOUBLE_EQ(barrier.spring_force(-1.0), options.max_force);
  f.model->update(f.q0, dq);
  barrier.update(agonist::TickContext{*f.model, 0.0, false});
  EXPECT_LE((barrier.torque() - spring).dot(dq), 1e-12) << "the damper's power";
}

TEST_F(ZoneTree, FarZonesGiveNothingAndAKeepInZonePushesInwards) {
  ZoneBarrier far(*f.model, capsules(), {box_beside(0.5)});
  f.model->update(f.q0, VectorXd::Zero(7));
  far.update(agonist::TickContext{*f.model, 0.0, false});
  EXPECT_TRUE(far.torque().isZero());
  EXPECT_EQ(far.stored_energy(), 0.0);
  // A sphere about the elbow whose boundary passes 2 cm beyond the capsules' far ends.
  const Vector3d tip = f.model->frame_position(f.model->frame_id("link5"), Vector3d(0, 0, 0.2));
  Zone cell = zone(ZoneShape::sphere, elbow, Vector3d((tip - elbow).norm() + 0.05 + 0.02, 0, 0), true);
  ZoneBarrier inside(*f.model, capsules(), {cell});
  inside.update(agonist::TickContext{*f.model, 0.0, false});
  EXPECT_NEAR(inside.clearance().minCoeff(), 0.02, 1e-3);
  // The torque moves the capsules' far end towards the sphere's centre: -grad V along it is positive.
  const double before = energy(inside, f.q0);
  const VectorXd q = f.q0 + 1e-4 * inside.torque().normalized();
  EXPECT_LT(energy(inside, q), before);
}

TEST_F(ZoneTree, AFrameTasksLawSeesItsTargetProjectedOutOfItsZones) {
  const Vector3d flange = f.model->frame_position(f.model->frame_id("flange"));
  Zone box = box_beside(0.0);
  box.centre = flange + Vector3d(0.0, 0.0, 0.05);  // the target 5 cm inside it, 5 cm below its top
  box.size = Vector3d(0.2, 0.2, 0.1);
  f.ee->set_target_position(box.centre);
  f.ee->set_target_zones({box}, 0.02, 0.01);
  f.model->update(f.q0, VectorXd::Zero(7));
  f.ee->update(agonist::TickContext{*f.model, 0.0, false});
  ASSERT_NE(f.ee->target_projection(), nullptr);
  EXPECT_TRUE(f.ee->target_projection()->active());
  EXPECT_TRUE(f.ee->target_position().isApprox(box.centre)) << "the commanded target is kept";
  Vector3d gradient;
  EXPECT_NEAR(box.signed_distance(f.ee->governed_position(), gradient), 0.02, 1e-12) << "the law's is projected";
  f.ee->set_target_zones({}, 0.02, 0.01);
  f.ee->update(agonist::TickContext{*f.model, 0.0, false});
  EXPECT_EQ(f.ee->target_projection(), nullptr);
  EXPECT_TRUE(f.ee->governed_position().isApprox(box.centre));
}

TEST_F(ZoneTree, BadInputIsRefusedNamingTheField) {
  using agonist_test::expect_config_error;
  expect_config_error([&] { ZoneBarrier(*f.model, {}, {box_beside(0.1)}); }, "capsules must name at least one link");
  expect_config_error([&] { ZoneBarrier(*f.model, {{"no_such_frame", Vector3d::Zero(), Vector3d::Zero(), 0.1}}, {}); },
                      "no_such_frame");
  expect_config_error([&] { ZoneBarrier(*f.model, {{"link4", Vector3d::Zero(), Vector3d::Zero(), -0.1}}, {}); },
                      "capsules[0].radius [m]");
  Zone flat = box_beside(0.1);
  flat.size.y() = 0.0;
  expect_config_error([&] { ZoneBarrier(*f.model, capsules(), {flat}); }, "zones[0] ('zone').size[1] [m]");
  Zone skew = box_beside(0.1);
  skew.rotation(0, 1) = 0.5;
  expect_config_error([&] { ZoneBarrier(*f.model, capsules(), {skew}); }, "rotation must be a rotation matrix");
  ZoneBarrierOptions options;
  options.margin = 0.0;
  expect_config_error([&] { ZoneBarrier(*f.model, capsules(), {}, options); }, "margin [m]");
}

}  // namespace

// No heap allocation inside a per-tick call: the global operator new is replaced by one that
// counts, and every update path (fixed and dynamic sizes, faults, wrong sizes, the projection's
// fast path and its eigen-decomposition fallback) runs between two readings of the counter.
// Eigen takes its buffers from malloc, not from operator new, so on glibc malloc is counted too,
// for the projection's paths and the whole control tick.
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "agonist/agonist.hpp"
#include "agonist/arm/cartesian_impedance.hpp"
#include "agonist/arm/joint_limit_barrier.hpp"
#include "agonist/arm/zones.hpp"
#include "allocation_counter.hpp"
#include "tree_fixture.hpp"

namespace {
std::atomic<long> allocations{0};
std::atomic<long> mallocs{0};
}

long agonist::testing::heap_allocations() noexcept { return allocations.load() + mallocs.load(); }

#if defined(__GLIBC__)
// glibc lets the executable define the malloc family and forward to its own implementation.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* memory, std::size_t size);
void* malloc(std::size_t size) noexcept {
  ++mallocs;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  ++mallocs;
  return __libc_calloc(count, size);
}
void* realloc(void* memory, std::size_t size) noexcept {
  ++mallocs;
  return __libc_realloc(memory, size);
}
}
constexpr bool counts_mallocs = true;
#else
constexpr bool counts_mallocs = false;
#endif

void* operator new(std::size_t size) {
  ++allocations;
  if (void* memory = std::malloc(size == 0 ? 1 : size)) return memory;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete[](void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t) noexcept { std::free(memory); }

namespace {

using agonist::FicOptions;
using agonist::FractalImpedance;
using agonist::LinearImpedance;
using agonist::Profile;
using agonist::Sigmoid;

TEST(Allocation, UpdatesDoNotAllocate) {
  const std::vector<Profile> profiles{Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(5000, 0.005, 0.006, 150),
                                      Sigmoid(5000, 0.005, 0.006, 150), Sigmoid(100, 0.057, 0.63, 100),
                                      Sigmoid(100, 0.057, 0.63, 100),   Sigmoid(100, 0.057, 0.63, 100)};
  FicOptions options;
  options.hold_period = 1e-3;
  options.damping = 1.0;
  FractalImpedance<6> fixed(profiles, options);
  FractalImpedance<> dynamic(profiles, options);
  FractalImpedance<3> elbow(Sigmoid(5000, 0.01, 0.011, 50));
  // a multi-band axis on every band of both sides, and a retune to another bands profile built
  // before the loop (copying a Profile shares its table)
  const agonist::Bands bands(5000, agonist::BandSide{0.004, {{0.004, 0.005, 40}, {0.007, 0.008, 90}}},
                             agonist::BandSide{0.003, {{0.005, 0.006, 30}}});
  const agonist::Bands other_bands(4000, agonist::BandSide{0.005, {{0.005, 0.006, 150}}});
  FractalImpedance<3> bands_elbow(bands, options);
  auto joints = LinearImpedance<7>::diagonal(Eigen::Matrix<double, 7, 1>::Constant(10.0),
                                            Eigen::Matrix<double, 7, 1>::Constant(1.0));
  auto joints_dynamic = LinearImpedance<>::diagonal(Eigen::VectorXd::Constant(7, 10.0), Eigen::VectorXd::Constant(7, 1.0));
  Eigen::Matrix<double, 6, 1> e, de;
  Eigen::VectorXd e_dynamic(6), de_dynamic(6), wrong(5), q(7), dq(7);
  Eigen::Matrix<double, 7, 1> q_fixed;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  wrong.setZero();
  double sink = 0.0;
  Eigen::Matrix<double, 6, 7> jacobian = Eigen::Matrix<double, 6, 7>::Random();
  Eigen::MatrixXd jacobian_dynamic = jacobian, stacked = Eigen::MatrixXd::Random(5, 7), level_torques(7, 3);
  Eigen::Matrix<double, 7, 7> mass = Eigen::Matrix<double, 7, 7>::Identity() * 2.0;
  mass(0, 1) = mass(1, 0) = 0.3;
  const Eigen::MatrixXd mass_dynamic = mass;
  Eigen::Matrix<double, 7, 1> tau, tau2 = Eigen::Matrix<double, 7, 1>::Ones();
  Eigen::VectorXd tau_dynamic(7);
  agonist::NullspaceProjector<6, 7> projection(6, 7);
  agonist::NullspaceProjector<> projection_dynamic(6, 7);
  agonist::NullspaceProjector<3, 7> translation(3, 7);
  agonist::NullspaceProjector<6, 7> near_singular(6, 7);
  Eigen::Matrix<double, 6, 7> parallel_rows = jacobian;  // rows 4 and 5 nearly parallel: the eigen path
  agonist::SuccessiveProjector hierarchy({3, 2}, 7);
  level_torques.setOnes();
  int fast_runs = 0, eigen_runs = 0;

  const long before = allocations.load();
  for (int k = 0; k < 2000; ++k) {
    const double t = 1e-3 * k;
    for (int i = 0; i < 6; ++i) {
      e[i] = 0.01 * std::sin(5.0 * t + i);
      de[i] = 0.05 * std::cos(5.0 * t + i);
    }
    if (k == 777) e[2] = std::nan("");
    e_dynamic = e;
    de_dynamic = de;
    q.setConstant(std::sin(t));
    dq.setConstant(std::cos(t));
    q_fixed = q;
    sink += fixed.update(e, de).sum() + fixed.update(e, de, -de).sum() + fixed.stored_energy();
    sink += dynamic.update(e_dynamic, de_dynamic).sum() + dynamic.update(e_dynamic, de_dynamic, de_dynamic).sum();
    sink += dynamic.update(wrong, de_dynamic).sum() + dynamic.stored_energy();
    sink += elbow.update(e.head<3>(), de.head<3>()).sum();
    sink += bands_elbow.update(e.head<3>(), de.head<3>(), -de.head<3>()).sum() + bands_elbow.stored_energy();
    bands_elbow.axis(k % 3).retune(k % 2 == 0 ? static_cast<const Profile&>(bands) : other_bands);
    sink += joints.update(q_fixed, q_fixed).sum() + joints.stored_energy();
    sink += joints_dynamic.update(q, dq).sum() + joints_dynamic.stored_energy();
    sink += agonist::pose_error(de.head<3>(), rotation, -de.head<3>(), rotation.transpose()).sum();
    sink += agonist::orientation_error(rotation, rotation.transpose(), agonist::OrientationError::euler_xyz).sum();
    jacobian(0, 0) = std::sin(t);
    jacobian_dynamic = jacobian;
    tau.setZero();
    agonist::superimpose(tau, jacobian, de);
    sink += projection.update(jacobian).sum() + projection.update(jacobian, mass).sum();
    projection.project(tau, tau2, tau);
    sink += tau.sum() + projection_dynamic.update(jacobian_dynamic, mass_dynamic).sum();
    sink += projection_dynamic.update(jacobian_dynamic).sum();
    projection_dynamic.project(tau, tau2, tau_dynamic);
    sink += translation.update(jacobian.topRows<3>(), mass).sum() + tau_dynamic.sum();
    fast_runs += projection.conditioning_is_estimate() + translation.conditioning_is_estimate();
    parallel_rows.row(5) = parallel_rows.row(4) + 1e-6 * std::sin(t) * jacobian.row(0);
    sink += near_singular.update(parallel_rows, mass).sum() + near_singular.damping();
    eigen_runs += !near_singular.conditioning_is_estimate();
    hierarchy.update(stacked, mass_dynamic);
    sink += hierarchy.torque(level_torques).sum();
    fixed.axis(1).retune(agonist::ProfileParameters{agonist::ProfileKind::sigmoid, 4000.0 + k, 0.005, 0.006, 150, 20});
  }
  const long after = allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations inside the control loop";
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_TRUE(fixed.fault());
  EXPECT_EQ(fast_runs, 2 * 2000) << "the projections of a well-conditioned J take the fast path";
  EXPECT_EQ(eigen_runs, 2000) << "nearly parallel rows take the eigen path";
}

TEST(Allocation, ProjectionPathsDoNotMalloc) {
  // Both paths with fixed sizes and the fast path with dynamic sizes take nothing from malloc
  // either. (The dynamic-size eigen path does: Eigen's tridiagonalization allocates a work vector.)
  if (!counts_mallocs) GTEST_SKIP() << "malloc is counted on glibc only";
  using Matrix67 = Eigen::Matrix<double, 6, 7>;
  const Matrix67 jacobian = Matrix67::Random();
  Matrix67 parallel_rows = jacobian;
  Eigen::Matrix<double, 7, 7> mass = Eigen::Matrix<double, 7, 7>::Identity() * 2.0;
  mass(0, 1) = mass(1, 0) = 0.3;
  Eigen::MatrixXd jacobian_dynamic = jacobian, stacked = jacobian.topRows<5>();
  const Eigen::MatrixXd mass_dynamic = mass;
  agonist::NullspaceProjector<6, 7> fast(6, 7), near_singular(6, 7);
  agonist::NullspaceProjector<3, 7> translation(3, 7);
  agonist::NullspaceProjector<> fast_dynamic(6, 7);
  agonist::SuccessiveProjector hierarchy({3, 2}, 7);
  double sink = 0.0;
  int fast_runs = 0, eigen_runs = 0;
  const long before = mallocs.load();
  for (int k = 0; k < 500; ++k) {
    const double s = std::sin(1e-3 * k);
    jacobian_dynamic(0, 0) = s;
    parallel_rows.row(5) = parallel_rows.row(4) + 1e-6 * s * jacobian.row(0);
    sink += fast.update(jacobian, mass).sum() + fast.update(jacobian).sum() +
            translation.update(jacobian.topRows<3>(), mass).sum();
    fast_runs += fast.conditioning_is_estimate() + translation.conditioning_is_estimate();
    sink += near_singular.update(parallel_rows, mass).sum() + near_singular.update(parallel_rows).sum();
    eigen_runs += !near_singular.conditioning_is_estimate();
    sink += fast_dynamic.update(jacobian_dynamic, mass_dynamic).sum() + fast_dynamic.update(jacobian_dynamic).sum();
    hierarchy.update(stacked, mass_dynamic);
    fast_runs += fast_dynamic.conditioning_is_estimate() + hierarchy.projector(1).conditioning_is_estimate();
  }
  const long after = mallocs.load();
  EXPECT_EQ(after - before, 0) << "mallocs inside the control loop";
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(fast_runs, 4 * 500);
  EXPECT_EQ(eigen_runs, 500);
}

TEST(Allocation, TheWholeTickDoesNotAllocate) {
  agonist::testing::TreeFixture f;
  using agonist::NodePtr;
  auto tool_law = std::make_shared<agonist::FractalImpedance<>>(std::vector<Profile>(3, Sigmoid(500, 0.01, 0.02, 20)));
  auto tool = std::make_shared<agonist::FrameTask>(  // a point 0.1 m off the frame: the offset Jacobian
      *f.model, "link7", agonist::TaskLaw(tool_law),
      std::vector<agonist::FrameAxis>{agonist::FrameAxis::x, agonist::FrameAxis::y, agonist::FrameAxis::z},
      Eigen::Vector3d(0.0, 0.0, 0.1));
  tool->set_target_position(Eigen::Vector3d(0.3, 0.0, 0.8));
  auto superposition =
      std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow, f.joints, tool}, true);
  auto projection = std::make_shared<agonist::NullspaceProjection>(
      std::vector<agonist::TaskPtr>{f.ee}, std::vector<NodePtr>{f.elbow, f.joints}, agonist::Weighting::mass);
  auto hierarchy = std::make_shared<agonist::Hierarchy>(std::vector<std::vector<agonist::TaskPtr>>{{f.elbow}},
                                                        std::vector<NodePtr>{f.ee, f.joints}, agonist::Weighting::identity);
  auto feedback = std::make_shared<agonist::ForceFeedback>(f.elbow, 5.0);
  auto franka = std::make_shared<agonist::CartesianImpedance>(f.ee, f.joints);  // damped projector, C(q, dq) dq
  f.ee->set_governor(1e-3, Eigen::VectorXd::Constant(6, 0.05));  // the reference governor on a frame and the joints
  f.joints->set_governor(1e-3, Eigen::VectorXd::Constant(7, 0.5));
  std::vector<agonist::Controller> controllers;
  for (const NodePtr& root : std::vector<NodePtr>{superposition, projection, hierarchy, feedback, franka})
    controllers.emplace_back(f.model, root);
  agonist::OutputStageOptions stage;  // with an output stage, a repeated sequence is a predicted state
  stage.period = 1e-3;
  stage.torque_limits = Eigen::VectorXd::Constant(7, 200.0);
  controllers.emplace_back(f.model, superposition, stage);
  agonist::RobotState state = f.state(f.q0, Eigen::VectorXd::Zero(7)), bad = state, short_state = state;
  bad.q[1] = std::nan("");
  short_state.q.resize(5);
  state.has_force = true;
  double sink = 0.0;
  const long before = allocations.load(), mallocs_before = mallocs.load();
  for (int k = 0; k < 50; ++k) {
    state.q[0] = f.q0[0] + 0.01 * std::sin(0.1 * k);
    state.dq[0] = 0.1 * std::cos(0.1 * k);
    state.force = 0.1 * k;
    state.sequence = static_cast<std::uint64_t>(k / 3);
    for (agonist::Controller& controller : controllers) {
      sink += controller.torque(state).sum() + controller.telemetry().sum();
      sink += controller.torque(bad).sum() + controller.torque(short_state).sum();
      controller.reset();
    }
  }
  EXPECT_EQ(allocations.load() - before, 0);
  if (counts_mallocs) {
    EXPECT_EQ(mallocs.load() - mallocs_before, 0) << "Eigen's or Pinocchio's buffers";
  }
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(Allocation, TheOutputStageDoesNotAllocate) {
  agonist::testing::TreeFixture f;
  using agonist::NodePtr;
  agonist::OutputStageOptions options;
  options.period = 1e-3;
  options.torque_limits = Eigen::VectorXd::Constant(7, 50.0);
  f.elbow->set_admittance(agonist::AdmittanceOptions{});  // hand guiding on the observer's estimate, set before the
                                                          // controllers lay out the elbow's telemetry
  auto superposition = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, f.elbow, f.joints}, true);
  auto barrier = std::make_shared<agonist::JointLimitBarrier>(*f.model, 0.1, Eigen::VectorXd::Constant(7, 100.0));
  agonist::Zone box;  // a keep-out box against the elbow's capsule, within the margin at q0
  box.centre = f.model->frame_position(f.model->frame_id("link4")) + Eigen::Vector3d(0.0, 0.15, 0.0);
  box.size = Eigen::Vector3d(0.3, 0.1, 0.3);
  agonist::Zone cell = box;  // and a keep-in sphere about it
  cell.shape = agonist::ZoneShape::sphere;
  cell.size = Eigen::Vector3d::Constant(0.5);
  cell.keep_in = true;
  auto zones = std::make_shared<agonist::ZoneBarrier>(
      *f.model, std::vector<agonist::LinkCapsule>{{"link4", Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 0.2), 0.05}},
      std::vector<agonist::Zone>{box, cell});
  auto with_barrier = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.ee, barrier, zones}, false);
  agonist::Controller controller(f.model, superposition, options), barrier_controller(f.model, with_barrier, options);
  auto guided = std::make_shared<agonist::Superposition>(std::vector<NodePtr>{f.elbow}, false);
  agonist::Controller guided_controller(f.model, guided, options);
  guided_controller.set_force_observer(f.elbow);
  agonist::OutputStage stage(options);
  agonist::RobotState state = f.state(f.q0, Eigen::VectorXd::Zero(7)), bad = state, short_state = state;
  bad.q[1] = std::nan("");
  short_state.dq.resize(5);
  const Eigen::VectorXd hold = Eigen::VectorXd::Constant(7, 2.0), short_torque = Eigen::VectorXd::Zero(3);
  Eigen::VectorXd torque = Eigen::VectorXd::Constant(7, 80.0);
  const double lower = f.model->lower_limits()[3];
  double sink = 0.0;
  const long before = allocations.load(), mallocs_before = mallocs.load();
  for (int k = 0; k < 200; ++k) {
    state.q[3] = lower + 0.05 * (1.0 + std::sin(0.1 * k));  // inside the barrier's margin
    state.dq[3] = 0.5 * std::cos(0.1 * k);
    state.sequence = k % 40 < 25 ? static_cast<std::uint64_t>(k) : 0;  // fresh, then frozen
    torque[2] = k % 7 == 0 ? std::nan("") : 10.0 * std::sin(0.3 * k);
    sink += controller.torque(state).sum() + controller.telemetry().sum() + barrier_controller.torque(state).sum();
    sink += controller.torque(bad).sum() + controller.torque(short_state).sum() + guided_controller.torque(state).sum();
    f.elbow->set_interaction_force(Eigen::Vector3d(20.0 * std::sin(0.2 * k), 0.0, 5.0));
    sink += stage.apply(torque, state.q, state.dq, state.sequence, hold, agonist::FaultReason::none, 0.2, k % 3 == 0).sum();
    sink += stage.apply(short_torque, state.dq, state.sequence, hold).sum();
    if (k % 50 == 20) controller.stop();  // the hold, the dead reckoning on the frozen ticks, the release
    if (k % 50 == 49) controller.reset();
    if (k % 50 == 49) guided_controller.reset();
    if (k == 99) stage.restart();
    if (k == 120) stage.stop();
  }
  EXPECT_EQ(allocations.load() - before, 0);
  if (counts_mallocs) {
    EXPECT_EQ(mallocs.load() - mallocs_before, 0) << "Eigen's buffers";
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GT(stage.counts().safe_mode, 0U);
}

TEST(Allocation, CounterSeesAllocations) {
  const long before = allocations.load();
  Eigen::VectorXd* volatile vector = new Eigen::VectorXd(100);  // volatile: the pair may not be elided
  delete vector;
  EXPECT_GT(allocations.load() - before, 0) << "the counting operator new is in use";
  if (!counts_mallocs) return;
  const long mallocs_before = mallocs.load();
  const Eigen::VectorXd buffer = Eigen::VectorXd::Zero(100);
  EXPECT_GT(mallocs.load() - mallocs_before, 0) << "the counting malloc sees Eigen's buffers";
  EXPECT_EQ(buffer.sum(), 0.0);
}

}  // namespace

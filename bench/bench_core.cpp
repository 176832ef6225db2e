// Cost of the per-tick core calls, as ratios to a baseline measured in the same run: the bare
// 6x7 J^T h product that every task-space controller pays anyway (the machine is shared and
// noisy, so only ratios are meaningful). Rounds are interleaved and the median is reported.
// A second table compares the 6-axis FIC update with the public implementation of paper 000
// (authors_fic below) on the same inputs. The last line is one JSON object of all the ratios.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <agonist/agonist.hpp>

#include "timing.hpp"

namespace {

using agonist::bench::median;
using agonist::bench::print_ratios_json;
using agonist::bench::time_per_call;

template <typename T>
inline void keep(T const& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

constexpr int kCalls = 200000;
constexpr int kRounds = 15;

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The per-axis gains of authors_fic, in the paper's symbols.
struct AuthorsGains {
  Vector6d stiffness;     ///< K0
  Vector6d linear_limit;  ///< x0
  Vector6d saturation;    ///< xb
  Vector6d max_force;     ///< F_max
};

double authors_sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/// The FIC of paper 000 as its authors' public code computes it, written here from the arithmetic
/// of PassiveController::FractalImpedanceControl in github.com/wxmerkt/superimposition_of_passive_taskspace_controllers,
/// stack_of_task_space_controllers_core/include/stack_of_task_space_controllers_core/fractal_impedance_controller.hpp.
/// Per axis, with e the error, v the measured velocity (de/dt = -v for a still target) and
/// b = (xb - x0) / 20 recomputed on every call:
/// - diverging when sgn(e) == -sgn(v) or |v| < 1e-2: x_max := e, F = K0 e for |e| < x0, else
///   sgn(e) (dF (1 - exp(-(|e| - x0)/b)) + K0 x0) with dF = F_max - K0 x0 (plain exp, and no
///   separate branch beyond xb: the sigmoid keeps approaching F_max there);
/// - converging: x_max kept (e if it is not finite); F = 0 when |x_max / 2| < 1e-6, else
///   F = U / (x_max/2)^2 (e - x_max/2) with U = E(x_max) (K0 x_max^2 / 2 below x0, else
///   F_max |x_max| - F_max x0 + K0 x0^2 / 2 - b dF + b dF exp(-(|x_max| - x0)/b)), clamped to
///   |F| <= F_max.
/// Left out: the gain scaling the original applies to F_max and K0 on every call, and its
/// (F, x_max) pair returned by value; both would only add to its time.
void authors_fic(const AuthorsGains& gains, const Vector6d& error, const Vector6d& velocity, Vector6d& peak_error,
                 Vector6d& force) {
  for (int i = 0; i < 6; ++i) {
    const double k0 = gains.stiffness[i], x0 = gains.linear_limit[i], f_max = gains.max_force[i];
    const double b = (gains.saturation[i] - x0) / 20.0;
    const double e = error[i];
    if (authors_sign(e) == -authors_sign(velocity[i]) || std::abs(velocity[i]) < 1e-2) {
      peak_error[i] = e;
      if (std::abs(e) < x0) {
        force[i] = k0 * e;
      } else {
        force[i] = authors_sign(e) * ((1.0 - std::exp(-(std::abs(e) - x0) / b)) * (f_max - k0 * x0) + k0 * x0);
      }
      continue;
    }
    if (!std::isfinite(peak_error[i])) peak_error[i] = e;
    const double x_max = peak_error[i], half_peak = 0.5 * x_max;
    if (std::abs(half_peak) < 1e-6) {
      force[i] = 0.0;
      continue;
    }
    const double delta_f = f_max - k0 * x0;
    const double storage =
        std::abs(x_max) < x0
            ? 0.5 * k0 * x_max * x_max
            : f_max * std::abs(x_max) - f_max * x0 + 0.5 * k0 * x0 * x0 - b * delta_f +
                  b * delta_f * std::exp(-(std::abs(x_max) - x0) / b);
    force[i] = storage / (half_peak * half_peak) * (e - half_peak);
    if (std::abs(force[i]) > f_max) force[i] = authors_sign(e - half_peak) * f_max;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool smoke = agonist::bench::smoke_run(argc, argv, "bench_core");
  const int calls = smoke ? 20 : kCalls, rounds = smoke ? 1 : kRounds;
  using Matrix67 = Eigen::Matrix<double, 6, 7>;
  using Vector7d = Eigen::Matrix<double, 7, 1>;

  const agonist::Sigmoid translation(5000, 0.005, 0.006, 150), rotation(100, 0.057, 0.63, 100);
  const std::vector<agonist::Profile> profiles{translation, translation, translation, rotation, rotation, rotation};
  agonist::FractalImpedance<6> fic(profiles);
  agonist::FractalImpedance<> fic_dynamic(profiles);
  agonist::FractalImpedance<3> elbow(agonist::Sigmoid(5000, 0.01, 0.011, 50));
  const Matrix67 jacobian = Matrix67::Random();
  const Eigen::Matrix<double, 3, 7> elbow_jacobian = Eigen::Matrix<double, 3, 7>::Random();
  Eigen::Matrix<double, 7, 7> mass = Eigen::Matrix<double, 7, 7>::Identity();
  mass.topLeftCorner<3, 3>() += 0.2 * Eigen::Matrix3d::Ones();
  agonist::NullspaceProjector<6, 7> projection(6, 7);
  agonist::ProjectionOptions eigen_path_only;
  eigen_path_only.fast_path = false;
  agonist::NullspaceProjector<6, 7> projection_eigen(6, 7, eigen_path_only);
  for (int offset = 0; offset < 8; ++offset) {  // the Jacobians the projection cases cycle through
    projection.update(jacobian + 1e-3 * offset * Matrix67::Ones(), mass);
    projection_eigen.update(jacobian + 1e-3 * offset * Matrix67::Ones(), mass);
    if (!projection.conditioning_is_estimate() || projection_eigen.conditioning_is_estimate()) {
      std::fprintf(stderr, "bench_core: the projection cases would not time the paths they name\n");
      return 1;
    }
  }
  const Vector7d joint_torque = Vector7d::Ones();
  Vector7d tau;
  // Inputs cycle through every branch of the profile and both phases.
  std::vector<Vector6d> errors(256), rates(256);
  for (int k = 0; k < 256; ++k) {
    for (int i = 0; i < 6; ++i) {
      errors[k][i] = 0.008 * std::sin(0.05 * k + i);
      rates[k][i] = 0.4 * std::cos(0.05 * k + i);
    }
  }
  const std::vector<Eigen::VectorXd> dynamic_errors(errors.begin(), errors.end());
  const std::vector<Eigen::VectorXd> dynamic_rates(rates.begin(), rates.end());

  // The comparison with authors_fic: the same six axes, on two kinds of input (v = -de, a still
  // target). Smooth: e = 1.2 xb sin(w t + i) per axis at 1 kHz with a 1.024 s period, so every
  // branch is visited but the branch and the phase change rarely from one tick to the next.
  // Random: e uniform in [-1.5 xb, 1.5 xb] and de uniform in [-0.1, 0.1], so the branch, the
  // phase and the rest test (|v| < 1e-2) change unpredictably. 2^14 random ticks: a sequence of
  // 2^10 ticks, repeated within a round, is partly learnt by the branch predictor (both random
  // cases then run about twice as fast, which is no longer a random input).
  AuthorsGains gains;
  for (int i = 0; i < 6; ++i) {
    const agonist::Profile& p = profiles[static_cast<std::size_t>(i)];
    gains.stiffness[i] = p.stiffness();
    gains.linear_limit[i] = p.linear_limit();
    gains.saturation[i] = p.saturation();
    gains.max_force[i] = p.max_force();
  }
  // Input sequences of a power-of-two length, so call i reads tick i & (length - 1).
  struct Inputs {
    explicit Inputs(std::size_t ticks) : error(ticks), rate(ticks), velocity(ticks), mask(ticks - 1) {}
    std::vector<Vector6d> error, rate, velocity;
    std::size_t mask;
    const Vector6d& at(const std::vector<Vector6d>& values, int i) const {
      return values[static_cast<std::size_t>(i) & mask];
    }
  };
  constexpr std::size_t kSmoothTicks = std::size_t{1} << 10, kRandomTicks = std::size_t{1} << 14;
  Inputs smooth(kSmoothTicks), random(kRandomTicks);
  const double pi = std::acos(-1.0), tick = 1e-3, frequency = 2.0 * pi / (static_cast<double>(kSmoothTicks) * tick);
  for (std::size_t k = 0; k < kSmoothTicks; ++k) {
    for (int i = 0; i < 6; ++i) {
      const double amplitude = 1.2 * gains.saturation[i], angle = frequency * tick * static_cast<double>(k) + i;
      smooth.error[k][i] = amplitude * std::sin(angle);
      smooth.rate[k][i] = amplitude * frequency * std::cos(angle);
    }
    smooth.velocity[k] = -smooth.rate[k];
  }
  std::mt19937 rng(2020);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (std::size_t k = 0; k < kRandomTicks; ++k) {
    for (int i = 0; i < 6; ++i) {
      random.error[k][i] = 1.5 * gains.saturation[i] * unit(rng);
      random.rate[k][i] = 0.1 * unit(rng);
    }
    random.velocity[k] = -random.rate[k];
  }
  // The defaults (antagonist rule, no rest band), and the authors' law (original rule, v_rest 1e-2).
  agonist::FicOptions authors_law;
  authors_law.rule = agonist::ConvergenceRule::original;
  authors_law.rest_band = 1e-2;
  agonist::FractalImpedance<6> fic_smooth(profiles), fic_random(profiles);
  agonist::FractalImpedance<6> fic_law_smooth(profiles, authors_law), fic_law_random(profiles, authors_law);
  Vector6d authors_peak_smooth = Vector6d::Zero(), authors_peak_random = Vector6d::Zero(), authors_force;
  const auto agonist_on = [](agonist::FractalImpedance<6>& controller, const Inputs& inputs) {
    return [&controller, &inputs](int i) {
      keep(controller.update(inputs.at(inputs.error, i), inputs.at(inputs.rate, i), inputs.at(inputs.velocity, i)));
    };
  };
  const auto authors_on = [&](Vector6d& peak, const Inputs& inputs) {
    return [&gains, &peak, &inputs, &authors_force](int i) {
      authors_fic(gains, inputs.at(inputs.error, i), inputs.at(inputs.velocity, i), peak, authors_force);
      keep(authors_force);
    };
  };

  struct Case {
    std::string name;
    std::function<void(int)> body;
    std::vector<double> ns;
  };
  std::vector<Case> cases{
      {"baseline: tau = J^T h (6x7)", [&](int i) {
         tau.noalias() = jacobian.transpose() * errors[i & 255];
         keep(tau);
       }, {}},
      {"FractalImpedance<6>::update", [&](int i) { keep(fic.update(errors[i & 255], rates[i & 255])); }, {}},
      {"FractalImpedance<Dynamic>(6)::update",
       [&](int i) { keep(fic_dynamic.update(dynamic_errors[i & 255], dynamic_rates[i & 255])); }, {}},
      {"two-task superposition tick (FIC<6>, FIC<3>, 2 J^T h)", [&](int i) {
         tau.setZero();
         agonist::superimpose(tau, jacobian, fic.update(errors[i & 255], rates[i & 255]));
         agonist::superimpose(tau, elbow_jacobian,
                              elbow.update(errors[i & 255].head<3>(), rates[i & 255].head<3>()));
         keep(tau);
       }, {}},
      {"NullspaceProjector<6,7> update, W = M(q), fast path", [&](int i) {
         keep(projection.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones(), mass));
       }, {}},
      {"NullspaceProjector<6,7> update, W = M(q), eigen path forced", [&](int i) {
         keep(projection_eigen.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones(), mass));
       }, {}},
      {"NullspaceProjector<6,7> update + project, W = I", [&](int i) {
         projection.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones());
         projection.project(tau, joint_torque, tau);
         keep(tau);
       }, {}},
      {"Sigmoid::force (one evaluation)", [&](int i) { keep(translation.force(errors[i & 255][i % 6])); }, {}},
      {"Sigmoid::energy (one evaluation)", [&](int i) { keep(translation.energy(errors[i & 255][i % 6])); }, {}},
      // The comparison: each agonist case is divided by the authors' case of the same round.
      {"smooth: authors_fic (paper 000's public code)", authors_on(authors_peak_smooth, smooth), {}},
      {"smooth: FractalImpedance<6>::update (defaults)", agonist_on(fic_smooth, smooth), {}},
      {"smooth: FractalImpedance<6>::update (authors' law)", agonist_on(fic_law_smooth, smooth), {}},
      {"random: authors_fic (paper 000's public code)", authors_on(authors_peak_random, random), {}},
      {"random: FractalImpedance<6>::update (defaults)", agonist_on(fic_random, random), {}},
      {"random: FractalImpedance<6>::update (authors' law)", agonist_on(fic_law_random, random), {}},
  };
  for (int round = 0; round < rounds; ++round)
    for (Case& c : cases) c.ns.push_back(time_per_call(c.body, calls));

  const double baseline = median(cases[0].ns);
  std::vector<std::pair<std::string, double>> ratios;
  std::printf("agonist core benchmark: median of %d rounds of %d calls; ratio = time / baseline\n", rounds, calls);
  std::printf("%-56s %10s %8s\n", "call", "ns/call", "ratio");
  for (const Case& c : cases) {
    std::printf("%-56s %10.2f %8.2f\n", c.name.c_str(), median(c.ns), median(c.ns) / baseline);
    ratios.emplace_back(c.name, median(c.ns) / baseline);
  }

  // agonist / authors per round (both measured within the same round), then the median.
  const auto times_of = [&](const std::string& name) -> const std::vector<double>& {
    return std::find_if(cases.begin(), cases.end(), [&](const Case& c) { return c.name == name; })->ns;
  };
  std::printf("\nFractalImpedance<6>::update against authors_fic on the same inputs; ratio = agonist / authors\n");
  for (const std::string input : {"smooth", "random"}) {
    const std::vector<double>& authors = times_of(input + ": authors_fic (paper 000's public code)");
    for (const std::string options : {"defaults", "authors' law"}) {
      const std::vector<double>& agonist = times_of(input + ": FractalImpedance<6>::update (" + options + ")");
      std::vector<double> per_round;
      for (std::size_t round = 0; round < agonist.size(); ++round) per_round.push_back(agonist[round] / authors[round]);
      const std::string name = input + ": FractalImpedance<6> (" + options + ") / authors_fic";
      std::printf("%-56s %19.2f\n", name.c_str(), median(per_round));
      ratios.emplace_back(name, median(per_round));
    }
  }

  print_ratios_json(ratios);
  return 0;
}

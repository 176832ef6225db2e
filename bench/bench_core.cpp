// Cost of the per-tick core calls, as ratios to a baseline measured in the same run: the bare
// 6x7 J^T h product that every task-space controller pays anyway (the machine is shared and
// noisy, so only ratios are meaningful). Rounds are interleaved and the median is reported; the
// last line is one JSON object {"ratios": {call: ratio}}, as every benchmark of the project ends.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <agonist/agonist.hpp>

namespace {

template <typename T>
inline void keep(T const& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

constexpr int kCalls = 200000;
constexpr int kRounds = 15;

/// Nanoseconds per call of `body(i)`, for i in [0, kCalls).
double time_per_call(const std::function<void(int)>& body) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) body(i);
  const auto stop = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(stop - start).count() / kCalls;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

/// `text` as a JSON string.
std::string json_string(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

/// `value` rounded to 3 decimals, written as Python's json writes a float (3.2, 1.0, 321.457).
std::string json_ratio(double value) {
  char digits[64];
  std::snprintf(digits, sizeof digits, "%.3f", value);
  std::string text = digits;
  while (text.back() == '0' && text[text.size() - 2] != '.') text.pop_back();
  return text;
}

}  // namespace

int main() {
  using Vector6d = Eigen::Matrix<double, 6, 1>;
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
  agonist::NullspaceProjection<6, 7> projection(6, 7);
  agonist::ProjectionOptions eigen_path_only;
  eigen_path_only.fast_path = false;
  agonist::NullspaceProjection<6, 7> projection_eigen(6, 7, eigen_path_only);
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
      {"NullspaceProjection<6,7> update, W = M(q), fast path", [&](int i) {
         keep(projection.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones(), mass));
       }, {}},
      {"NullspaceProjection<6,7> update, W = M(q), eigen path forced", [&](int i) {
         keep(projection_eigen.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones(), mass));
       }, {}},
      {"NullspaceProjection<6,7> update + project, W = I", [&](int i) {
         projection.update(jacobian + 1e-3 * (i & 7) * Matrix67::Ones());
         projection.project(tau, joint_torque, tau);
         keep(tau);
       }, {}},
      {"Sigmoid::force (one evaluation)", [&](int i) { keep(translation.force(errors[i & 255][i % 6])); }, {}},
      {"Sigmoid::energy (one evaluation)", [&](int i) { keep(translation.energy(errors[i & 255][i % 6])); }, {}},
  };
  for (int round = 0; round < kRounds; ++round)
    for (Case& c : cases) c.ns.push_back(time_per_call(c.body));

  const double baseline = median(cases[0].ns);
  std::printf("agonist core benchmark: median of %d rounds of %d calls; ratio = time / baseline\n", kRounds, kCalls);
  std::printf("%-62s %10s %8s\n", "call", "ns/call", "ratio");
  std::string ratios;
  for (const Case& c : cases) {
    std::printf("%-62s %10.2f %8.2f\n", c.name.c_str(), median(c.ns), median(c.ns) / baseline);
    ratios += (ratios.empty() ? "" : ", ") + json_string(c.name) + ": " + json_ratio(median(c.ns) / baseline);
  }
  std::printf("{\"ratios\": {%s}}\n", ratios.c_str());
  return 0;
}

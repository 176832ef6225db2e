// Rung 2: one FIC axis on a mass. A 1 kg mass [kg] is released from rest 5.1 mm from its target,
// under rung 1's profile, at a 1 kHz zero-order hold (the force is computed once per 1 ms tick and
// held), with both convergence rules. An FIC axis is a state machine: while the error grows
// (diverging) it pushes back with F(e) and remembers the largest error x_max; while the error
// shrinks (converging) it is a linear spring K_c (e - x_max / 2), whose stiffness the convergence
// rule sets: "original" (paper 000) or "antagonist" (paper 001). 02_fic_axis.py is the same
// program in Python and prints the same lines.
#include <cstdio>

#include <agonist/agonist.hpp>

int main() {
  const agonist::Sigmoid profile(/*stiffness=*/5000.0, /*linear_limit=*/0.005, /*saturation=*/0.006,
                                 /*max_force=*/150.0);
  for (const auto rule : {agonist::ConvergenceRule::original, agonist::ConvergenceRule::antagonist}) {
    agonist::FicOptions options;
    options.rule = rule;
    agonist::FractalImpedance<1> fic(profile, options);  // parameters validated here
    const double mass = 1.0, dt = 1e-3;
    double x = 0.0051, v = 0.0;
    std::printf("rule %s\n", rule == agonist::ConvergenceRule::original ? "original" : "antagonist");
    for (int k = 0; k <= 30; ++k) {
      const double h = fic.update(Eigen::Matrix<double, 1, 1>(-x), Eigen::Matrix<double, 1, 1>(-v))[0];
      if (k % 3 == 0)
        std::printf("t %5.1f ms  x %8.4f mm  h %9.3f N  %s\n", k * dt * 1e3, x * 1e3, h,
                    fic.axis(0).diverging() ? "diverging" : "converging");
      v += h / mass * dt;  // the force is held for the whole tick
      x += v * dt;
    }
  }
  return 0;
}

// Rung 5: force feedback by haptic exploration (paper 001). A 1 kg mass [kg] on a line, driven by
// one FIC axis, must press on a wall with 10 N [N]; it does not know where the wall is. Each 1 ms
// tick, HapticExploration moves the axis's reference x_d^h [m] by a step proportional to the
// force still missing, F_d - F, using the force F [N] sensed one tick earlier: while the mass is
// free the reference runs ahead, once the wall pushes back it slows, and it stops where the
// sensed force equals F_d. The FIC bounds the force at every step of the way (F_max = 30 N).
// 05_force_feedback.py is the same program in Python and prints the same lines.
#include <algorithm>
#include <cstdio>

#include <agonist/agonist.hpp>

int main() {
  const double mass = 1.0, dt = 1e-3;                     // [kg], the control period [s]
  const double wall = 0.01, wall_stiffness = 2000.0;      // wall surface [m], its stiffness [N/m]
  const double desired_force = 10.0, stiffness = 1000.0;  // F_d [N], the axis's K_0 [N/m]
  agonist::FicOptions options;
  options.damping = 20.0;  // D [N s/m]
  agonist::FractalImpedance<1> fic(agonist::Sigmoid(stiffness, /*linear_limit=*/0.02, /*saturation=*/0.022,
                                                    /*max_force=*/30.0),
                                   options);
  // contact_offset x_d = 0: no guess of where the contact is, so it explores from the first tick.
  agonist::HapticExploration haptic(desired_force, stiffness, /*contact_offset=*/0.0, /*sigma=*/0.01);
  double x = 0.0, v = 0.0, sensed = 0.0, reference = haptic.reference();
  std::printf("%7s %9s %14s %9s\n", "t [s]", "x [mm]", "x_d^h [mm]", "F [N]");
  for (int k = 0; k <= 2000; ++k) {
    const double previous_reference = reference;
    reference = haptic.update(x, sensed);                      // uses F(t-1)
    const double reference_rate = (reference - previous_reference) / dt;
    const Eigen::Matrix<double, 1, 1> error(reference - x), error_rate(reference_rate - v), velocity(v);
    const double h = fic.update(error, error_rate, velocity)[0];
    sensed = wall_stiffness * std::max(0.0, x - wall);        // what the wall's force sensor reads
    if (k % 200 == 0) std::printf("%7.3f %9.4f %14.4f %9.4f\n", k * dt, x * 1e3, reference * 1e3, sensed);
    v += (h - sensed) / mass * dt;                              // the mass's dynamics, h held for the tick
    x += v * dt;
  }
  return 0;
}

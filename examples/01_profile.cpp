// Rung 1: a force profile and its energy. The fractal impedance controller (FIC) pushes back on
// an error e = x_d - x [m] with a force F(e) [N] that grows like a spring near the target and
// saturates at F_max far from it; E(e) [J] is the energy that force stores. This prints paper
// 000's end-effector profile next to a plain spring of the same stiffness: the spring's force
// and energy grow without bound, the profile's force stops at F_max and its energy grows only
// linearly. 01_profile.py is the same program in Python and prints the same lines.
#include <cstdio>

#include <agonist/agonist.hpp>

int main() {
  // K_0 = 5000 N/m up to x_0 = 5 mm, then a smooth bend to F_max = 150 N, reached at x_b = 6 mm.
  const agonist::Sigmoid profile(/*stiffness=*/5000.0, /*linear_limit=*/0.005, /*saturation=*/0.006,
                                 /*max_force=*/150.0);
  const agonist::Linear spring(/*stiffness=*/5000.0);  // F = K_0 e, the linear impedance baseline
  std::printf("sigmoid: peak force %.1f N, steepest slope %.1f N/m\n", profile.peak_force(), profile.max_slope());
  std::printf("%8s %10s %10s %10s %10s\n", "e [mm]", "F [N]", "E [mJ]", "spring F", "spring E");
  // Errors [m]: the linear region up to x_0 = 5 mm, the bend, and saturation beyond x_b = 6 mm.
  for (const double e : {0.0, 0.002, 0.004, 0.005, 0.00505, 0.0051, 0.0052, 0.0055, 0.006, 0.008, 0.010}) {
    std::printf("%8.2f %10.3f %10.4f %10.3f %10.4f\n", e * 1e3, profile.force(e), profile.energy(e) * 1e3,
                spring.force(e), spring.energy(e) * 1e3);
  }
  // The profile is odd: an error of the other sign gives the opposite force and the same energy.
  std::printf("F(-8 mm) = %.3f N, E(-8 mm) = %.4f mJ\n", profile.force(-0.008), profile.energy(-0.008) * 1e3);
  return 0;
}

"""Rung 1: a force profile and its energy. The fractal impedance controller (FIC) pushes back on
an error e = x_d - x [m] with a force F(e) [N] that grows like a spring near the target and
saturates at F_max far from it; E(e) [J] is the energy that force stores. This prints paper
000's end-effector profile next to a plain spring of the same stiffness: the spring's force and
energy grow without bound, the profile's force stops at F_max and its energy grows only
linearly. 01_profile.cpp is the same program in C++ and prints the same lines."""

import agonist as ag

# K_0 = 5000 N/m up to x_0 = 5 mm, then a smooth bend to F_max = 150 N, reached at x_b = 6 mm.
profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)
spring = ag.Linear(stiffness=5000.0)  # F = K_0 e, the linear impedance baseline
print(f"sigmoid: peak force {profile.peak_force:.1f} N, steepest slope {profile.max_slope:.1f} N/m")
print(f"{'e [mm]':>8} {'F [N]':>10} {'E [mJ]':>10} {'spring F':>10} {'spring E':>10}")
# Errors [m]: the linear region up to x_0 = 5 mm, the bend, and saturation beyond x_b = 6 mm.
for e in (0.0, 0.002, 0.004, 0.005, 0.00505, 0.0051, 0.0052, 0.0055, 0.006, 0.008, 0.010):
    print(f"{e * 1e3:8.2f} {profile.force(e):10.3f} {profile.energy(e) * 1e3:10.4f} "
          f"{spring.force(e):10.3f} {spring.energy(e) * 1e3:10.4f}")
# The profile is odd: an error of the other sign gives the opposite force and the same energy.
print(f"F(-8 mm) = {profile.force(-0.008):.3f} N, E(-8 mm) = {profile.energy(-0.008) * 1e3:.4f} mJ")

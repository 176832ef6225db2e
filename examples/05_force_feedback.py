"""Rung 5: force feedback by haptic exploration (paper 001). A 1 kg mass [kg] on a line, driven by
one FIC axis, must press on a wall with 10 N [N]; it does not know where the wall is. Each 1 ms
tick, HapticExploration moves the axis's reference x_d^h [m] by a step proportional to the force
still missing, F_d - F, using the force F [N] sensed one tick earlier: while the mass is free the
reference runs ahead, once the wall pushes back it slows, and it stops where the sensed force
equals F_d. The FIC bounds the force at every step of the way (F_max = 30 N).
05_force_feedback.cpp is the same program in C++ and prints the same lines."""

import agonist as ag

mass, dt = 1.0, 1e-3  # [kg], the control period [s]
wall, wall_stiffness = 0.01, 2000.0  # wall surface [m], its stiffness [N/m]
desired_force, stiffness = 10.0, 1000.0  # F_d [N], the axis's K_0 [N/m]
fic = ag.FractalImpedance([ag.Sigmoid(stiffness, linear_limit=0.02, saturation=0.022, max_force=30.0)],
                          damping=20.0)  # D [N s/m]
# contact_offset x_d = 0: no guess of where the contact is, so it explores from the first tick.
haptic = ag.HapticExploration(desired_force, stiffness, contact_offset=0.0, sigma=0.01)
x, v, sensed, reference = 0.0, 0.0, 0.0, haptic.reference
print(f"{'t [s]':>7} {'x [mm]':>9} {'x_d^h [mm]':>14} {'F [N]':>9}")
for k in range(2001):
    previous_reference = reference
    reference = haptic.update(x, sensed)  # uses F(t-1)
    reference_rate = (reference - previous_reference) / dt
    h = fic.update([reference - x], [reference_rate - v], [v])[0]
    sensed = wall_stiffness * max(0.0, x - wall)  # what the wall's force sensor reads
    if k % 200 == 0:
        print(f"{k * dt:7.3f} {x * 1e3:9.4f} {reference * 1e3:14.4f} {sensed:9.4f}")
    v += (h - sensed) / mass * dt  # the mass's dynamics, h held for the tick
    x += v * dt

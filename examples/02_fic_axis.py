"""Rung 2: one FIC axis on a mass. A 1 kg mass [kg] is released from rest 5.1 mm from its target,
under rung 1's profile, at a 1 kHz zero-order hold (the force is computed once per 1 ms tick and
held), with both convergence rules. An FIC axis is a state machine: while the error grows
(diverging) it pushes back with F(e) and remembers the largest error x_max; while the error
shrinks (converging) it is a linear spring K_c (e - x_max / 2), whose stiffness the convergence
rule sets: "original" (paper 000) or "antagonist" (paper 001). 02_fic_axis.cpp is the same program
in C++ and prints the same lines."""

import agonist as ag

profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)
for rule in ("original", "antagonist"):
    fic = ag.FractalImpedance([profile], rule=rule)  # parameters validated here
    mass, dt = 1.0, 1e-3
    x, v = 0.0051, 0.0
    print(f"rule {rule}")
    for k in range(31):
        h = fic.update([-x], [-v])[0]  # error e = x_d - x with x_d = 0, and its rate
        if k % 3 == 0:
            phase = "diverging" if fic.diverging[0] else "converging"
            print(f"t {k * dt * 1e3:5.1f} ms  x {x * 1e3:8.4f} mm  h {h:9.3f} N  {phase}")
        v += h / mass * dt  # the force is held for the whole tick
        x += v * dt

"""Rung 6: faults, caught by the output stage. The KUKA LWR 4+ (bundled MJCF model, simulated in
MuJoCo, compensating its own gravity) moves joints 2 and 4 by 0.2 rad [rad] under a joint-space
FIC, through an output stage: the last step before a real torque interface, which saturates
every command at the joint limits [N m], limits its rate [N m/s], and latches a safe mode with
the first reason it finds: a damping of the joints, tau = -D_safe dq, while dq can be trusted,
else the last command ramped to zero (a real arm's brakes take over from there). The same move
runs three times at 1 kHz [Hz]:
  healthy       the sensors are fine;
  nan_burst     from 0.2 s, five readings of dq [rad/s] are NaN (a corrupted packet);
  frozen_state  from 0.2 s, the driver keeps sending the same reading with the same sequence
                number (a hung bus): the watchdog trips after 10 repeats.
Every 100 ms it prints the output stage's fault reason, the largest command [N m] and the
arm's largest joint speed [rad/s]; at the end, how many ticks each stage acted on.
06_faults.cpp is the same program in C++ and prints the same lines."""

import mujoco
import numpy as np

import agonist as ag
from agonist import sim

RATE, DURATION = 1000.0, 0.6  # control rate [Hz], simulated time [s]
FAULT_TICK = 200  # the fault starts 0.2 s in
Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])  # start posture [rad]
MOVE = np.array([0.0, 0.2, 0.0, 0.2, 0.0, 0.0, 0.0])  # the target, from q0 [rad]
COUNTS = ("ticks", "non_finite", "repeated_state", "stale", "saturated", "rate_limited", "safe_mode", "stalled")

path = ag.models.path("kuka_lwr4")
robot = ag.Robot.from_mjcf(path)


def run(fault: str) -> None:
    # One FIC axis per joint: K_0 300 N m/rad up to 0.1 rad, F_max 40 N m; D 10 N m s/rad.
    joints = ag.JointTask(robot, ag.FractalImpedance([ag.Sigmoid(300.0, 0.1, 0.12, 40.0)] * 7, damping=10.0),
                          target=Q0 + MOVE)
    # The output stage at 1 kHz, on the model's torque limits, with its defaults (1000 N m/s).
    controller = ag.Controller(joints, output_stage=ag.OutputStage(rate_hz=RATE))
    world = sim.World(path, robot_gravity_compensation=True)
    world.reset(Q0)
    steps = sim.physics_steps_per_tick(RATE, world.timestep)
    print(f"run {fault}")
    for k in range(int(RATE * DURATION) + 1):
        frozen = fault == "frozen_state" and k >= FAULT_TICK
        if not frozen:  # a frozen driver sends its last reading again, sequence number included
            q, dq, sequence = world.data.qpos.copy(), world.data.qvel.copy(), k + 1
        if fault == "nan_burst" and FAULT_TICK <= k < FAULT_TICK + 5:
            dq = np.full(7, np.nan)
        tau = controller.torque(q, dq, sequence=sequence)
        if k % 100 == 0:
            print(f"  t {k / RATE:4.2f} s  fault {controller.fault_reason.name:<16} "
                  f"max |tau| {np.abs(tau).max():8.3f} N m"
                  f"  max |dq| {np.abs(world.data.qvel).max():7.4f} rad/s")
        world.data.ctrl[:] = tau
        for _ in range(steps):
            mujoco.mj_step(world.model, world.data)
    counts = controller.output_stage_counts
    print("  counts " + " ".join(f"{name}={counts[name]}" for name in COUNTS))


for fault in ("healthy", "nan_burst", "frozen_state"):
    run(fault)

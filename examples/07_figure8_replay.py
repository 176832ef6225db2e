"""Rung 7: paper 000's figure-of-8 on the LWR 4+, planned and run in Python by the reproduction app
(``pip install ".[experiments]"``), with the plan written for 07_figure8_replay.cpp, which runs
the same loop with no Python at all.

The script plans the figure-of-8 with the experiment's own planning (``arm_on_path.plan``, config
``figure8``), runs the experiment's loop (``arm_on_path.simulate_rule``: the MuJoCo world, the
end-effector 6-D FIC and the elbow 3-D FIC superimposed, model-free, ideal sensors) once per law
(the papers' law and the sampled-data law), prints each run's end-effector RMSE on the true state
and writes the plan file: the world, the controller's laws as each run used them and the
references of every tick. Usage:

    python examples/07_figure8_replay.py [--duration S] [--rule original|antagonist]
                                         [--arm-gravity-compensation] --out plan.bin
    <build tree>/examples/07_figure8_replay plan.bin

Both print one line per law, ``rmse_mm law=<name> x=<mm> y=<mm> z=<mm>``; the two must agree.

Plan file format (version 1; little-endian; u32/u64 unsigned integers, f64 IEEE doubles; a
string is a u32 byte count followed by its UTF-8 bytes, no terminator):

    8 bytes   magic "AGF8PLAN"
    u32       version (1)
    u32       n, the joints
    u64       N, the control ticks
    f64       control rate [Hz]
    f64       physics timestep [s]
    u32       physics steps per control tick (mj_step calls, ctrl held over them)
    u32       flags: bit 0 the arm's own gravity compensation (World), bit 1 the controller's g(q)
    f64 x 2   joint friction added by World: viscous [N m s/rad], Coulomb [N m]
    u64       the first measured tick (every tick from it to the end enters the RMSE)
    string    the MJCF file (MuJoCo's world and the controller's Pinocchio model)
    string    the end-effector frame (a site or body in MuJoCo, a frame in Pinocchio)
    string    the elbow frame
    u32       the end-effector orientation error: 0 rotation_vector, 1 euler_xyz
    f64 x n   q(0) [rad] (dq(0) = 0)
    f64 x n   the model's length factors, f64 x n its mass factors (RobotModel::scaled)
    u32       L, the laws; then per law:
      string  its name ("papers" or "sampled-data")
      9 axes: end-effector x, y, z, rx, ry, rz, then elbow x, y, z; each
        u32 profile kind (0 sigmoid, 1 linear), f64 K_0, x_0, x_b, F_max, S,
        u32 rule (0 original, 1 antagonist), f64 v_rest, u32 rest phase (0 diverging,
        1 unchanged), f64 D, f64 hold period T, f64 delay d [ticks]
    N rows of 24 f64, the references of tick k:
      p_d (3) [m], R_d (9, row-major), v_d (3) [m/s], w_d (3) [rad/s] of the end-effector,
      p_d (3) [m], v_d (3) [m/s] of the elbow
"""

from __future__ import annotations

import argparse
import struct
import sys

import numpy as np

from agonist.app import registry
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import plant_from
from agonist.arm import models
from agonist.arm.robot import Robot

MAGIC = b"AGF8PLAN"
VERSION = 1
LAWS = ("papers", "sampled-data")
PROFILE_KINDS = {"sigmoid": 0, "linear": 1}
RULES = {"original": 0, "antagonist": 1}
REST_PHASES = {"diverging": 0, "unchanged": 1}
ORIENTATIONS = {"rotation_vector": 0, "euler_xyz": 1}


def configuration(duration: float, rule: str, law: str, arm_gravity_compensation: bool) -> dict:
    """The packaged figure8 configuration with one rule and one law (and a shorter run, or the
    arm's own gravity compensation)."""
    overrides = {"run.rules": [rule], "law.kind": law}
    if arm_gravity_compensation:
        overrides["plant.robot_gravity_compensation"] = True
    if duration > 0:
        overrides["run.duration_s"] = duration
    return registry.resolve("figure8", overrides)


def require_replicable(config: dict) -> None:
    """07_figure8_replay.cpp replicates ideal sensors in a world without obstacles or pushes."""
    if not plant_from(config["plant"]).sensors().ideal:
        sys.exit("07_figure8_replay: the plant's sensors must be ideal (no noise, delay or drops)")
    if config["obstacles"] or config["pushes"]["enabled"]:
        sys.exit("07_figure8_replay: the C++ replay runs the free figure-of-8 (no obstacles, no pushes)")


def ee_rmse_mm(config: dict, plan, result) -> np.ndarray:
    """x, y, z RMSE [mm] of the end-effector on the true state over the measured ticks, as
    arm_on_path.measure computes it (without its rounding)."""
    ticks = len(result.trace)
    error = arm_on_path.true_errors(config, plan, result)["end_effector"][:, :3]
    return np.sqrt(np.mean(error[plan.measured[:ticks]] ** 2, axis=0)) * 1e3


def first_measured_tick(measured: np.ndarray) -> int:
    first = int(np.argmax(measured))
    if not measured[first] or not measured[first:].all():
        raise ValueError("07_figure8_replay: the measured ticks must run from one tick to the end")
    return first


def per_joint(factors, joints: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(factors, dtype=float), (joints,))


class Writer:
    """Little-endian fields appended to one byte string."""

    def __init__(self):
        self.parts = []

    def raw(self, data: bytes) -> None:
        self.parts.append(data)

    def put(self, fmt: str, *values) -> None:
        self.parts.append(struct.pack("<" + fmt, *values))

    def doubles(self, values) -> None:
        self.parts.append(np.ascontiguousarray(values, dtype="<f8").tobytes())

    def string(self, text: str) -> None:
        data = text.encode()
        self.put("I", len(data))
        self.raw(data)

    def content(self) -> bytes:
        return b"".join(self.parts)


def write_law(writer: Writer, name: str, tasks: dict) -> None:
    """The profile and FicOptions of every axis, as the run's tasks used them."""
    writer.string(name)
    for task in (tasks["end_effector"], tasks["elbow"]):
        fic = task.law
        for axis, profile in enumerate(fic.profiles):
            options = fic.options(axis)
            sigmoid = profile.kind == "sigmoid"
            writer.put("I", PROFILE_KINDS[profile.kind])
            writer.doubles([profile.stiffness, profile.linear_limit if sigmoid else 0.0,
                            profile.saturation if sigmoid else 0.0, profile.max_force if sigmoid else 0.0,
                            profile.shape])
            writer.put("I", RULES[options.rule.name])
            writer.doubles([options.rest_band])
            writer.put("I", REST_PHASES[options.rest_phase.name])
            writer.doubles([options.damping, options.hold_period, options.delay_ticks])


def references(config: dict, plan) -> np.ndarray:
    """N x 24: the targets the experiment's schedules give the two tasks at every tick."""
    ee = plan.references[config["end_effector"]["frame"]]
    elbow = plan.references[config["elbow"]["frame"]]
    ticks = len(plan.times)
    rotation = np.broadcast_to(np.asarray(plan.track.rotation, dtype=float).reshape(1, 9), (ticks, 9))
    return np.hstack([ee.positions, rotation, ee.velocities[:, :3], ee.velocities[:, 3:],
                      elbow.positions, elbow.velocities[:, :3]])


def plan_file(config: dict, plan, runs: dict) -> bytes:
    """The whole plan file (see the module docstring) for the runs {law: RuleRun}."""
    first_run = next(iter(runs.values()))
    world, trace = first_run.world, first_run.trace
    joints = world.model.nv
    flags = (1 if world.robot_gravity_compensation else 0) | (2 if config["run"]["gravity_compensation"] else 0)
    writer = Writer()
    writer.raw(MAGIC)
    writer.put("IIQ", VERSION, joints, len(plan.times))
    writer.doubles([plan.rate, world.timestep])
    writer.put("II", trace.meta["physics_steps_per_tick"], flags)
    writer.doubles(world.friction)
    writer.put("Q", first_measured_tick(plan.measured))
    writer.string(world.path)
    writer.string(config["end_effector"]["frame"])
    writer.string(config["elbow"]["frame"])
    writer.put("I", ORIENTATIONS[config["end_effector"]["orientation"]])
    writer.doubles(plan.track.q[0])
    writer.doubles(per_joint(config["model_error"]["lengths"], joints))
    writer.doubles(per_joint(config["model_error"]["masses"], joints))
    writer.put("I", len(runs))
    for law, run in runs.items():
        write_law(writer, law, run.tasks)
    writer.doubles(references(config, plan))
    return writer.content()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=0.0, metavar="S",
                        help="simulated seconds (default: the whole figure-of-8, ramp and 4 periods)")
    parser.add_argument("--rule", choices=tuple(RULES), default="original", help="the FIC convergence rule")
    parser.add_argument("--arm-gravity-compensation", action="store_true",
                        help="the arm adds its own exact g(q) to the command (plant.robot_gravity_compensation)")
    parser.add_argument("--out", required=True, help="the plan file to write")
    args = parser.parse_args(argv)

    configs = {law: configuration(args.duration, args.rule, law, args.arm_gravity_compensation) for law in LAWS}
    base = configs[LAWS[0]]
    require_replicable(base)
    robot = Robot.from_mjcf(models.path(base["run"]["robot"]))
    plan = arm_on_path.plan(base, robot)
    runs = {}
    for law, config in configs.items():
        runs[law] = arm_on_path.simulate_rule(config, plan, args.rule)
        x, y, z = ee_rmse_mm(config, plan, runs[law])
        print(f"rmse_mm law={law} x={x:.9f} y={y:.9f} z={z:.9f}")
    with open(args.out, "wb") as file:
        file.write(plan_file(base, plan, runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Rung 8: your own arm from a URDF.

An arm description no one here wrote (example-robot-data's Franka Panda, or any .urdf or MJCF
given as the first argument) made into one file for MuJoCo and Pinocchio, a nominal posture found
from the arm's own model, FIC gains designed for it at 1 kHz, then the end-effector and elbow FICs
superposed move the hand 5 cm in 1 s from where it starts (the elbow to where the posture optimiser
puts it), on the hardware plant (the arm's own gravity
compensation, one tick of delay, encoder noise) behind the output stage.

    python examples/08_your_arm.py [ARM.urdf [END_EFFECTOR [ELBOW]]]

Needs ``pip install 'agonist[robots]'`` for the Panda.
"""

import sys
import warnings

import numpy as np

from agonist import (
    Controller,
    FractalImpedance,
    FrameTask,
    OutputStage,
    Robot,
    Superposition,
    describe_arm,
    design_gains,
    models,
)
from agonist.planning import PosturalOptimizer
from agonist.planning.placement import find_nominal_postures
from agonist.sim import TargetSchedule, simulate
from agonist.sim.plant import Plant

RATE = 1000.0  # control rate [Hz]
DURATION = 2.0  # simulated time [s]
MOVE = np.array([0.0, 0.05, 0.0])  # the hand's target from where it starts [m]
MOVE_TIME = 1.0  # the move's duration [s]


def main(argv):
    source = argv[1] if len(argv) > 1 else models.resolve("panda")
    end_effector = argv[2] if len(argv) > 2 else None
    elbow = argv[3] if len(argv) > 3 else "auto"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the dropped COLLADA visuals: arm.notes keeps them
        arm = describe_arm(source, end_effector, elbow)
    print(f"arm: {len(arm.arm_joints)} joints, end-effector {arm.end_effector}, elbow {arm.elbow}, "
          f"locked {sorted(arm.locked)}")
    print("torque limits [N m]:", " ".join(f"{v:g}" for v in arm.torque_limits))
    robot = Robot.load(arm.path)
    nominal = find_nominal_postures(robot, arm.end_effector, count=1)[0]
    print("nominal posture [rad]:", " ".join(f"{v:.3f}" for v in nominal.q))
    plant = Plant.preset_named("hardware")
    design = design_gains(robot, arm.end_effector, arm.elbow, nominal.q[None], RATE,
                          delay_ticks=plant.delay_ticks, position_noise=plant.position_noise,
                          velocity_noise=plant.velocity_noise)
    print(design.as_toml())
    tasks = [FrameTask(robot, arm.end_effector, FractalImpedance.pose(design.end_effector_translation,
                                                                       design.end_effector_rotation),
                       name="end_effector")]
    if arm.elbow is not None:
        tasks.append(FrameTask(robot, arm.elbow, FractalImpedance.position(design.elbow_translation), name="elbow"))
    controller = Controller(Superposition(tasks), output_stage=OutputStage(rate_hz=RATE))
    start = nominal.position
    goal = PosturalOptimizer(robot, arm.end_effector, nominal=nominal.q).solve(start + MOVE, nominal.rotation,
                                                                                q_start=nominal.q)
    times = np.arange(int(DURATION * RATE)) / RATE
    share = 0.5 - 0.5 * np.cos(np.pi * np.minimum(times / MOVE_TIME, 1.0))  # a smooth start and stop

    def along(first, last):
        return first + share[:, None] * (last - first)

    targets = [TargetSchedule(tasks[0], along(start, start + MOVE), nominal.rotation)]
    if arm.elbow is not None:  # the elbow to where the posture optimiser puts it for the moved hand
        robot.update(nominal.q)
        elbow_start = robot.frame_position(arm.elbow).copy()
        robot.update(goal)
        targets.append(TargetSchedule(tasks[1], along(elbow_start, robot.frame_position(arm.elbow))))
    world = plant.world(arm.path, RATE)
    trace = simulate(world, controller, RATE, DURATION, nominal.q, sensors=plant.sensors(seed=0), targets=targets)
    final = world.frame_poses(arm.end_effector, trace["q"][-1:])[0][0]
    print(f"final error {np.linalg.norm(start + MOVE - final) * 1e3:.2f} mm of a {np.linalg.norm(MOVE) * 1e3:.0f} mm "
          f"move, fault {controller.fault_reason.name}, max |tau| "
          f"{np.abs(trace['torque_command']).max():.1f} N m, all finite {np.isfinite(trace['torque_command']).all()}")


if __name__ == "__main__":
    main(sys.argv)

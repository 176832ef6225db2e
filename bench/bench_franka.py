"""The Franka loop's compute time against the bare control call, measured in the same run: the
time from libfranka's readOnce returning to writeOnce being called, per tick of a FrankaLoop
holding the simulated FR3 (franky-sim on a loopback address), against Controller.torque on the
same states called from Python alone. The issue's goal is a ratio of at most 3 at the median; the
p99, the max and the ticks over libfranka's budget of about 500 us are printed too. Beside the
warm baseline (the call repeated back to back) it times the same call once after each 1 ms sleep,
as a loop that waits for the robot calls it: what waking up costs on this machine, with no
libfranka in it.
Needs the franka extra. Run: python bench/bench_franka.py (--smoke: 0.3 s)
"""

import json
import time
import timeit
import warnings

import numpy as np

import agonist as ag
from agonist.robots import FrankaLoop, FrankySim, fr3_urdf, franka_output_stage
from timing import scaled

#: The loop's run [s of the robot's time] and the bare calls timed per state.
SECONDS, CALLS = scaled(5.0, 0.3), scaled(20, 1)
#: libfranka's budget for receive, compute and send [s].
BUDGET_S = 500e-6


def main():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = ag.describe_arm(fr3_urdf())
    robot = ag.Robot.load(arm.path)
    ee = ag.FrameTask(robot, arm.end_effector, ag.FractalImpedance.pose(
        translation=ag.Sigmoid(stiffness=1000, linear_limit=0.01, saturation=0.05, max_force=20),
        rotation=ag.Sigmoid(stiffness=20, linear_limit=0.1, saturation=0.5, max_force=5)))
    controller = ag.Controller(ag.Superposition([ee]), output_stage=franka_output_stage(robot))
    with FrankySim() as simulated:
        loop = FrankaLoop(controller, simulated.address, realtime="ignore")
        robot.update(np.array(loop.state().q))
        ee.set_target(robot.frame_position(arm.end_effector).copy(), robot.frame_rotation(arm.end_effector).copy())
        record = loop.run(SECONDS).arrays()
    states = list(zip(record["q"][::50], record["dq"][::50]))
    bare = np.array([timeit.timeit(lambda q=q, dq=dq: controller.torque(q, dq), number=CALLS) / CALLS
                     for q, dq in states])
    woken = []
    for q, dq in states * 10:
        time.sleep(1e-3)
        start = time.perf_counter()
        controller.torque(q, dq)
        woken.append(time.perf_counter() - start)
    compute = record["compute_s"]
    ratios = {"loop_compute_p50 / bare_torque_p50": round(float(np.median(compute) / np.median(bare)), 3),
              "loop_compute_p99 / bare_torque_p50": round(float(np.percentile(compute, 99) / np.median(bare)), 3),
              "torque_after_sleep_p50 / bare_torque_p50": round(float(np.median(woken) / np.median(bare)), 3)}
    print(f"agonist Franka loop benchmark: {len(compute)} ticks against franky-sim; ratio = time / the bare "
          f"Controller.torque call's median")
    print(f"{'call':<48} {'us':>8} {'ratio':>8}")
    print(f"{'baseline: Controller.torque (Python, alone)':<48} {1e6 * np.median(bare):8.1f} {1.0:8.2f}")
    for label, value in (("Controller.torque once after a 1 ms sleep, p50", np.median(woken)),
                         ("loop compute p50 (readOnce -> writeOnce)", np.median(compute)),
                         ("loop compute p99", np.percentile(compute, 99)), ("loop compute max", compute.max())):
        print(f"{label:<48} {1e6 * value:8.1f} {value / np.median(bare):8.2f}")
    print(f"ticks over libfranka's {1e6 * BUDGET_S:.0f} us budget: {int(np.sum(compute > BUDGET_S))} of {len(compute)}")
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()

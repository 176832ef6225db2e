"""The references of paper 000's 17 s figure-of-8 at 1 kHz on the LWR 4+ (``plan``: q_ref by the
postural optimisation, dq_ref, the flange's and elbow's references by forward kinematics), each
plan cold (nothing is cached between calls), as a ratio to the bare physics of the same run,
measured in the same run: mujoco.mj_step(m, d, nstep) once per control tick on the world's model
(17000 ticks x 4 physics steps), from q_ref(0) with no controller. Also checks that the plan is
the one of the former pure-Python implementation (kept below as the reference, run once) to
within 1e-9 in every planned array. Run: python bench/bench_plan.py (--smoke: 0.3 s of the path, once)"""

import json
import sys
import time

import mujoco
import numpy as np
import pinocchio as pin

from agonist.app import registry
from agonist.app.harness.arm_on_path import placed_path, plan
from agonist.app.harness.plant_law import plant_from
from agonist.arm import models
from agonist.arm.robot import Robot
from agonist.planning import LWR4_FIGURE_EIGHT_POSTURE, PosturalOptimizer
from agonist.sim import physics_steps_per_tick
from timing import report, scaled

ROUNDS = 5
TOLERANCE = 1e-9  # the largest difference to the former plan allowed in any planned array


class FormerPostureTracker:
    """The postural optimisation as it was in Python (NumPy, and Pinocchio's Python log3 and
    Jlog3), on the settings of a PosturalOptimizer: the reference the plan is checked against."""

    def __init__(self, optimizer: PosturalOptimizer):
        self.settings = optimizer
        self.robot = optimizer.robot.copy()

    def evaluate(self, q, position, rotation):
        """(e, A = -de/dq, |e_p| [m], |e_r| [rad]) at q."""
        s, robot = self.settings, self.robot
        robot.update(q)
        jacobian = robot.frame_jacobian(s._frame_id, s.offset)
        position_error = position - robot.frame_position(s._frame_id, s.offset)
        if not s.orientation:
            return position_error, jacobian[:3], float(np.linalg.norm(position_error)), 0.0
        deviation = rotation @ robot.frame_rotation(s._frame_id).T
        orientation_error = pin.log3(deviation)
        return (np.concatenate([position_error, orientation_error]),
                np.vstack([jacobian[:3], pin.Jlog3(deviation) @ jacobian[3:]]),
                float(np.linalg.norm(position_error)), float(np.linalg.norm(orientation_error)))

    def step(self, q, error, A, nominal, pull):
        s = self.settings
        above = q - (s.upper - s.limit_band)
        below = (s.lower + s.limit_band) - q
        limit_residual = np.where(above > 0, above, 0.0) - np.where(below > 0, below, 0.0)
        active = (limit_residual != 0.0).astype(float)
        hessian = s.pose_weight * A.T @ A
        hessian[np.diag_indices_from(hessian)] += s.limit_weight * active + s.posture_weights + s.regularisation
        gradient = s.pose_weight * A.T @ error - s.limit_weight * active * limit_residual
        step = np.linalg.solve(hessian, gradient)
        if pull > 0.0:
            constraints = np.vstack([A, np.eye(q.size)[active > 0]])
            step += pull * (np.eye(q.size) - np.linalg.pinv(constraints, rcond=1e-6) @ constraints) @ (nominal - q)
        largest = np.max(np.abs(step))
        if largest > s.max_step:
            step *= s.max_step / largest
        return np.clip(q + step, s.lower, s.upper)

    def converged(self, evaluation):
        return (evaluation[2] <= self.settings.position_precision
                and evaluation[3] <= self.settings.orientation_precision)

    def accepted(self, evaluation):
        return (evaluation[2] <= self.settings.position_tolerance
                and evaluation[3] <= self.settings.orientation_tolerance)

    def converge(self, q, position, rotation, nominal, budget, pull, pulled_iterations):
        evaluation = self.evaluate(q, position, rotation)
        for iteration in range(budget):
            pulling = pull > 0.0 and iteration < pulled_iterations
            if self.converged(evaluation) and not pulling:
                break
            q_next = self.step(q, evaluation[0], evaluation[1], nominal, pull if pulling else 0.0)
            settled = np.max(np.abs(q_next - q)) < 1e-7
            q, evaluation = q_next, self.evaluate(q_next, position, rotation)
            if settled and self.converged(evaluation):
                break
        return q, evaluation

    def solve(self, q_start, position, rotation, nominal, budget):
        s, best = self.settings, None
        random = np.random.default_rng(s.seed)
        for attempt in range(1 + s.restarts):
            start = q_start if attempt == 0 else random.uniform(s.lower, s.upper)
            q, evaluation = self.converge(start, position, rotation, nominal, budget, s.nominal_gain, budget)
            if self.accepted(evaluation):
                return q, evaluation
            score = evaluation[2] + evaluation[3] * 0.1
            if best is None or score < best[0]:
                best = (score, q, evaluation)
        return best[1], best[2]

    def track(self, trajectory, times, q_start):
        """(q_ref, dq_ref) along the trajectory."""
        s = self.settings
        q = s._start("track", q_start)
        nominal = s._nominal_for(q)
        positions, velocities = trajectory.sample(times)
        rotation = s._target_rotation(trajectory.rotation, q)
        joint_positions, jacobians = np.empty((times.size, self.robot.nv)), []
        for k, (t, position) in enumerate(zip(times, positions)):
            if k == 0:
                q, evaluation = self.solve(q, position, rotation, nominal, s.iterations)
            else:
                pull = -np.expm1(-(t - times[k - 1]) / s.nominal_time_constant)
                q, evaluation = self.converge(q, position, rotation, nominal, s.iterations_per_sample, pull, 1)
            assert self.accepted(evaluation), f"the former tracker does not reach the target at t = {t} s"
            joint_positions[k] = q
            jacobians.append(evaluation[1])
        finite_difference = np.gradient(joint_positions, times, axis=0)
        task_velocity = np.zeros(jacobians[0].shape[0])
        dq = np.empty_like(joint_positions)
        for k, A in enumerate(jacobians):
            task_velocity[:3] = velocities[k]
            inverse = np.linalg.pinv(A, rcond=1e-6)
            dq[k] = inverse @ task_velocity + finite_difference[k] - inverse @ (A @ finite_difference[k])
        return joint_positions, dq


def former_plan(config, robot, times) -> dict:
    """The planned arrays at ``times`` [s] as the former implementation made them: {name: array}."""
    frame, elbow = config["end_effector"]["frame"], config["elbow"]["frame"]
    optimizer = PosturalOptimizer(robot, frame, nominal=LWR4_FIGURE_EIGHT_POSTURE)
    trajectory = placed_path(config, robot)[0]
    q, dq = FormerPostureTracker(optimizer).track(trajectory, times, LWR4_FIGURE_EIGHT_POSTURE)
    arrays = {"q_ref": q, "dq_ref": dq}
    model = robot.copy()
    for name in (frame, elbow):
        positions, rotations, velocities = [], [], []
        for k in range(times.size):
            model.update(q[k])
            positions.append(model.frame_position(name))
            rotations.append(model.frame_rotation(name))
            velocities.append(model.frame_jacobian(name) @ dq[k])
        arrays.update({f"{name}.positions": np.array(positions), f"{name}.rotations": np.array(rotations),
                       f"{name}.velocities": np.array(velocities)})
    return arrays


def planned_arrays(config, plan_) -> dict:
    arrays = {"q_ref": plan_.track.q, "dq_ref": plan_.track.dq}
    for name in (config["end_effector"]["frame"], config["elbow"]["frame"]):
        reference = plan_.references[name]
        arrays.update({f"{name}.positions": reference.positions, f"{name}.rotations": reference.rotations,
                       f"{name}.velocities": reference.velocities})
    return arrays


def bare_physics(config, plan_):
    """A callable that steps the world's model as the run does, with no controller."""
    world = plant_from(config["plant"]).world(models.path(config["run"]["robot"]), plan_.rate)
    steps = physics_steps_per_tick(plan_.rate, world.timestep)
    ticks = len(plan_.times)

    def step_all():
        mujoco.mj_resetData(world.model, world.data)
        world.data.qpos[:] = plan_.track.q[0]
        mujoco.mj_forward(world.model, world.data)
        for _ in range(ticks):
            mujoco.mj_step(world.model, world.data, steps)

    return step_all, ticks, steps


def main():
    config = registry.resolve("figure8", scaled({}, {"run.duration_s": 0.3}))
    robot = Robot.from_mjcf(models.path(config["run"]["robot"]))
    first = plan(config, robot)
    step_all, ticks, steps = bare_physics(config, first)
    physics_name = f"baseline: mj_step(m, d, {steps}) x {ticks} ticks"
    plan_name = "plan: postural optimisation + references, cold"
    cases = {physics_name: step_all, plan_name: lambda: plan(config, robot)}
    timed = report(f"agonist planning benchmark: paper 000's figure-of-8, {ticks / first.rate:g} s at "
                   f"{first.rate:g} Hz ({ticks} samples)", cases, ROUNDS, unit="s")
    ratios, baseline = timed.ratios, timed.medians[physics_name]
    start = time.perf_counter()
    former = former_plan(config, robot, first.times)
    former_time = time.perf_counter() - start
    current = planned_arrays(config, plan(config, robot))
    differences = {name: float(np.max(np.abs(current[name] - former[name]))) for name in former}
    largest = max(differences, key=differences.get)
    print(f"the former Python plan took {former_time:.3f} s ({former_time / baseline:.2f} x the baseline)")
    print("max |plan - former plan|: " + ", ".join(f"{name} {value:.2e}" for name, value in differences.items()))
    verdict = "within" if differences[largest] <= TOLERANCE else "ABOVE"
    print(f"largest difference {differences[largest]:.2e} ({largest}), {verdict} the tolerance {TOLERANCE:g}")
    print(json.dumps({"ratios": ratios}))
    if differences[largest] > TOLERANCE:
        sys.exit(1)


if __name__ == "__main__":
    main()

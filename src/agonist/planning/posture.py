"""Postural optimisation (paper 000 sec. 2.6): an end-effector trajectory turned into a
joint reference q_ref(t), and every task's reference by forward kinematics of q_ref.

Method: damped Gauss-Newton (Levenberg-Marquardt) on the weighted least-squares cost of the
public implementation,

    c(q) = w_lim |r_lim(q)|^2 + w_pose |e(q)|^2 + |q - q_prev|_W^2,

with e = [p_d - p(q); log(R_d R(q)^T)] the end-effector pose error (position only when
``orientation=False``), r_lim the joint-limit cost (below), W = diag(7, 6, 5, 4, 3, 2, 1) and
q_prev the previous iterate, so that the last term damps the step (joint 1 moves least). One
iteration at q solves

    (w_pose A^T A + w_lim D + W + lambda I) dq = w_pose A^T e - w_lim D r_lim,

A = de/dq with a minus sign: [J_v; Jlog(R_d R^T) J_w] (J the frame Jacobian, world-aligned;
Jlog the inverse right Jacobian of SO(3)), D the diagonal of the active limit residuals and
lambda = 1e-3 the regularisation; the step is scaled down to at most 0.1 rad per joint.

Departures from the public implementation, each for a smooth, repeatable, limit-respecting
q_ref:

- iterations per sample: the public implementation runs one iteration per control tick; here
  each sample iterates (warm-started at the previous sample's solution) until the pose error is
  below ``position_precision`` / ``orientation_precision``, so q_ref does not lag the target.
- joint limits: r_lim,i is how far q_i is inside a band of width ``limit_band`` [rad] next to
  the hard bound, and q is clamped after every step to [q_min + margin, q_max - margin]
  (``limit_margin`` [rad]), so q_ref stays strictly inside the limits.
- nominal posture ("regularised towards a nominal posture"): with a redundant arm the
  damped steps alone let the self-motion drift (0.07 rad per cycle of the figure-of-8 on the
  LWR 4+), so a periodic target would not give a periodic q_ref. A step also moves q by
  gamma N (q_nom - q), N = I - C^+ C the projector onto the nullspace of C = [A; the rows of
  the joints inside their limit band], so the redundancy is resolved towards the nominal
  posture without biasing the pose error and without pushing a joint towards its limit.
  :meth:`PosturalOptimizer.solve` pulls by ``nominal_gain`` every iteration; ``track`` pulls
  once per sample by gamma = 1 - exp(-dt / ``nominal_time_constant``), a first-order lag in
  time, so q_ref does not depend on the sampling rate or on how many iterations a sample took.
- local minima: a single target that stays unreachable from the start is retried from
  ``restarts`` seeded random configurations before it is declared unreachable.

The iterations (e and A, the step, the stopping rules, the loop over a trajectory's samples) run
in C++ (:class:`agonist._core.PostureSolver`, include/agonist/planning/posture.hpp), as do the task
references' forward kinematics; this module checks the settings, draws the restarts and maps the
task velocities to dq_ref.

Units: SI, angles in rad.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np
import pinocchio as pin

from agonist._core import PostureSolver, frame_references
from agonist.arm.robot import Robot
from agonist.errors import ConfigError, UnreachableTargetError
from agonist.validation import non_negative, positive, rotation, vector, whole

#: The LWR 4+'s constant flange orientation for the figure-of-8 of paper 000: pointing down,
#: tilted 20 deg forward (a rotation of 160 deg about the world y-axis from the upright flange;
#: the flange's z-axis is (sin 160, 0, cos 160) = (0.34, 0, -0.94)). Chosen by tracking the 8 at
#: x = 0.6 m for pitches from 90 deg (horizontal, forward) to 180 deg (straight down): pointing
#: forward takes joint 6 through zero (the wrist singularity, joints 5 and 7 aligned) at the top
#: of the 8, with joint accelerations above 100 rad/s^2; straight down brings joint 6 within
#: 0.14 rad of its limit; at 160 deg every joint stays at least 0.57 rad from its limits,
#: |q_6| >= 0.57 rad, and the joint speeds stay below 0.9 rad/s at speed 1.
LWR4_FIGURE_EIGHT_ROTATION = pin.utils.rotate("y", np.deg2rad(160.0))
LWR4_FIGURE_EIGHT_ROTATION.flags.writeable = False

#: The LWR 4+'s nominal posture [rad] for the figure-of-8: the flange at the 8's centre
#: (0.6, 0, 0.5) m with :data:`LWR4_FIGURE_EIGHT_ROTATION`, elbow up (at (0.19, 0, 0.66) m),
#: joints 1, 3, 5, 7 at zero; joint 4 is 0.8 rad and joint 6 1.1 rad from their limits.
LWR4_FIGURE_EIGHT_POSTURE = np.array([0.0, -0.50421, 0.0, 1.29268, 0.0, -0.99564, 0.0])
LWR4_FIGURE_EIGHT_POSTURE.flags.writeable = False


@dataclass(frozen=True, eq=False)
class PostureTrack:
    """A joint reference along a trajectory (from :meth:`PosturalOptimizer.track`).

    Attributes:
        times: (N,) [s].
        q: (N, nv) q_ref [rad].
        dq: (N, nv) dq_ref [rad/s]: A^+ v_ref + (I - A^+ A) dq_fd, the task's reference velocity
            mapped exactly, the self-motion from central finite differences dq_fd of q_ref.
        positions: (N, 3) the end-effector targets [m].
        rotation: (3, 3) the end-effector's target orientation (constant).
        frame: the end-effector frame's name (or index).
    """

    times: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    positions: np.ndarray
    rotation: np.ndarray
    frame: object


class TaskReference(NamedTuple):
    """A frame's reference along a :class:`PostureTrack`: positions (N, 3) [m], rotations
    (N, 3, 3) and velocities (N, 6) [m/s; rad/s], world-aligned [linear; angular]."""

    positions: np.ndarray
    rotations: np.ndarray
    velocities: np.ndarray


_METRES_PER_RADIAN = 0.1  # ranks residuals that mix m and rad (a 1 deg error ~ a 1.7 mm one)


class _Evaluation(NamedTuple):
    error: np.ndarray      # e, 3 or 6 entries [m; rad]
    jacobian: np.ndarray   # A = -de/dq, 3 or 6 x nv
    position_error: float  # |p_d - p| [m]
    orientation_error: float  # |log(R_d R^T)| [rad], 0 when orientation is not controlled


def _private_copy(robot: Robot) -> Robot:
    """A Robot on the same model with its own data, so planning never disturbs the state that
    the controller's Robot holds for the current tick."""
    return robot.copy()


def _format(vector: np.ndarray) -> str:
    return np.array2string(np.asarray(vector), precision=4, suppress_small=True)


class PosturalOptimizer:
    """Inverse kinematics of one frame regularised to a nominal posture (module docstring).

    Args:
        robot: the controller's model; the optimiser works on a private copy of its data.
        frame: the end-effector frame (name or index), default the tool flange.
        nominal: q_nom [rad], the posture the redundancy is resolved towards; None: the start
            configuration of each :meth:`solve` / :meth:`track`.
        orientation: control the frame's orientation too (6-D task) or only its position (3-D).
        offset: a point [m] fixed on the frame, in its axes, to place instead of its origin
            (e.g. a tool centre point).
        pose_weight: w_pose of the pose error [1/m^2, 1/rad^2], default 1e3.
        limit_weight: w_lim of the joint-limit cost [1/rad^2], default 2e3.
        posture_weights: W [1/rad^2], per joint, default (nv, ..., 2, 1) = (7, ..., 1).
        regularisation: lambda [1/rad^2], default 1e-3.
        max_step: the largest joint change per iteration [rad], default 0.1.
        limit_margin: the hard bound's distance inside the joint limits [rad], default 0.02.
        limit_band: the width [rad] of the band inside the hard bound where the limit cost
            acts, default 0.05.
        nominal_gain: gamma of :meth:`solve` (and of the first sample of :meth:`track`), the
            fraction of the nullspace distance to the nominal posture removed per iteration,
            in [0, 1], default 0.1 (0: no pull).
        nominal_time_constant: tau [s] of the pull along :meth:`track`, default 0.2 s.
        position_tolerance: [m], default 1e-3: a target whose residual stays above is
            unreachable.
        orientation_tolerance: [rad], default 1 deg, likewise.
        position_precision: [m], default 1e-5: iterations stop once the position error is
            below this and the orientation error below ``orientation_precision``.
        orientation_precision: [rad], default 1e-5.
        iterations: the iteration budget of :meth:`solve` and of the first sample of
            :meth:`track`, default 500.
        iterations_per_sample: the budget of every later sample of :meth:`track`, default 50.
        restarts: the random restarts of :meth:`solve` (and the first sample of :meth:`track`)
            before a target is declared unreachable, default 8.
        seed: the seed of the restarts' random configurations, default 0.
    """

    def __init__(self, robot: Robot, frame="flange", nominal=None, orientation: bool = True, offset=None, *,
                 pose_weight: float = 1e3, limit_weight: float = 2e3, posture_weights=None,
                 regularisation: float = 1e-3, max_step: float = 0.1, limit_margin: float = 0.02,
                 limit_band: float = 0.05, nominal_gain: float = 0.1,
                 nominal_time_constant: float = 0.2, position_tolerance: float = 1e-3,
                 orientation_tolerance: float = np.deg2rad(1.0), position_precision: float = 1e-5,
                 orientation_precision: float = 1e-5, iterations: int = 500, iterations_per_sample: int = 50,
                 restarts: int = 8, seed: int = 0):
        owner = "PosturalOptimizer"
        self.robot = _private_copy(robot)
        self.frame = frame
        self._frame_id = self.robot.frame_id(frame)
        nv = self.robot.nv
        self.nominal = None if nominal is None else np.array(vector(owner, "nominal", nominal, nv, "rad"))
        self.orientation = bool(orientation)
        self.offset = None if offset is None else np.array(vector(owner, "offset", offset, 3, "m"))
        self.pose_weight = positive(owner, "pose_weight", pose_weight)
        self.limit_weight = non_negative(owner, "limit_weight", limit_weight)
        weights = np.arange(nv, 0, -1.0) if posture_weights is None else posture_weights
        self.posture_weights = np.array(vector(owner, "posture_weights", weights, nv, "1/rad^2"))
        if np.any(self.posture_weights < 0):
            raise ConfigError(f"{owner}: posture_weights must be non-negative, got {posture_weights}")
        self.regularisation = positive(owner, "regularisation", regularisation)
        self.max_step = positive(owner, "max_step", max_step)
        self.limit_margin = non_negative(owner, "limit_margin", limit_margin)
        self.limit_band = non_negative(owner, "limit_band", limit_band)
        self.nominal_gain = non_negative(owner, "nominal_gain", nominal_gain)
        if self.nominal_gain > 1.0:
            raise ConfigError(f"{owner}: nominal_gain must be in [0, 1], got {nominal_gain}")
        self.nominal_time_constant = positive(owner, "nominal_time_constant", nominal_time_constant)
        self.position_tolerance = positive(owner, "position_tolerance", position_tolerance)
        self.orientation_tolerance = positive(owner, "orientation_tolerance", orientation_tolerance)
        self.position_precision = positive(owner, "position_precision", position_precision)
        self.orientation_precision = positive(owner, "orientation_precision", orientation_precision)
        self.iterations = self._budget("iterations", iterations)
        self.iterations_per_sample = self._budget("iterations_per_sample", iterations_per_sample)
        self.restarts = whole(owner, "restarts", restarts, 0)
        self.seed = int(seed)
        self.lower = self.robot.lower_limits + self.limit_margin
        self.upper = self.robot.upper_limits - self.limit_margin
        if np.any(self.lower >= self.upper):
            raise ConfigError(f"{owner}: limit_margin {limit_margin} rad leaves no room inside the joint limits")
        self._solver = self._make_solver()

    def _make_solver(self) -> PostureSolver:
        """The C++ iterations (include/agonist/planning/posture.hpp) with this optimiser's settings,
        on their own copy of the model."""
        return PostureSolver(
            self.robot.model, self._frame_id, self.lower, self.upper, self.posture_weights,
            offset=np.zeros(3) if self.offset is None else self.offset, orientation=self.orientation,
            pose_weight=self.pose_weight, limit_weight=self.limit_weight, regularisation=self.regularisation,
            max_step=self.max_step, limit_band=self.limit_band, position_precision=self.position_precision,
            orientation_precision=self.orientation_precision, position_tolerance=self.position_tolerance,
            orientation_tolerance=self.orientation_tolerance)

    @staticmethod
    def _budget(name: str, value) -> int:
        return whole("PosturalOptimizer", name, value, 1)

    # --- one target ---------------------------------------------------------------------------

    def solve(self, position, rotation=None, q_start=None, iterations: Optional[int] = None) -> np.ndarray:
        """The configuration [rad] that places the frame at ``position`` [m] with ``rotation``.

        Args:
            position: the target position (3,) [m] in the base frame.
            rotation: the target orientation (3 x 3); None keeps the frame's orientation at
                ``q_start``. Ignored when ``orientation=False``.
            q_start: the initial guess [rad] (clamped inside the margin); default the nominal
                posture, or the middle of the joint range without one.
            iterations: the iteration budget, default ``self.iterations``.

        Raises:
            UnreachableTargetError: the residual stays above the tolerances (an unreachable
                target, or a local minimum from this start and every restart).
            ConfigError: the arguments have the wrong size or are not finite.
        """
        q = self._start("solve", q_start)
        position = vector("PosturalOptimizer.solve", "position", position, 3, "m")
        rotation = self._target_rotation(rotation, q)
        budget = self.iterations if iterations is None else self._budget("iterations", iterations)
        q, evaluation = self._solve(q, position, rotation, self._nominal_for(q), budget)
        if not self._accepted(evaluation):
            raise UnreachableTargetError(f"PosturalOptimizer: target {_format(position)} is unreachable "
                              f"({self._residual(evaluation)})")
        return q

    def _solve(self, q_start, position, rotation, nominal, budget: int):
        """Converges from q_start, then, while the residual is above the tolerances, from each
        of ``restarts`` random configurations (seeded: the same every call); returns the first
        accepted solution, or the one with the smallest residual."""
        tried = []
        random = np.random.default_rng(self.seed)
        for attempt in range(1 + self.restarts):
            start = q_start if attempt == 0 else random.uniform(self.lower, self.upper)
            q, evaluation = self._converge(start, position, rotation, nominal, budget, self.nominal_gain, budget)
            if self._accepted(evaluation):
                return q, evaluation
            tried.append((evaluation.position_error + evaluation.orientation_error * _METRES_PER_RADIAN, q, evaluation))
        _, q, evaluation = min(tried, key=lambda attempt: attempt[0])
        return q, evaluation

    def _start(self, method: str, q_start) -> np.ndarray:
        if q_start is None:
            q_start = self.nominal if self.nominal is not None else (self.lower + self.upper) / 2
        q = vector(f"PosturalOptimizer.{method}", "q_start", q_start, self.robot.nv, "rad")
        return np.clip(q, self.lower, self.upper)

    def _nominal_for(self, q_start: np.ndarray) -> np.ndarray:
        return q_start.copy() if self.nominal is None else np.clip(self.nominal, self.lower, self.upper)

    def _target_rotation(self, target, q: np.ndarray) -> np.ndarray:
        if target is None:
            self.robot.update(q)
            return self.robot.frame_rotation(self._frame_id)
        return np.array(rotation("PosturalOptimizer", "rotation", target))

    def _accepted(self, evaluation: _Evaluation) -> bool:
        return (evaluation.position_error <= self.position_tolerance
                and evaluation.orientation_error <= self.orientation_tolerance)

    def _residual(self, evaluation: _Evaluation) -> str:
        text = f"residual {evaluation.position_error:.3g} m"
        if self.orientation:
            text += f", {np.rad2deg(evaluation.orientation_error):.3g} deg"
        return text

    def _converge(self, q, position, rotation, nominal, budget: int, pull: float, pulled_iterations: int):
        """Iterates from q until converged or the budget is spent; returns q and its errors.

        The first ``pulled_iterations`` iterations pull by the fraction ``pull`` towards the
        nominal posture; iterating stops once the pose is within the precisions and either the
        pulling iterations are over or the pull has settled (a step below 1e-7 rad). The
        iterations run in C++ (:class:`agonist._core.PostureSolver`)."""
        q, _ = self._solver.converge(q, position, rotation, nominal, budget, pull, pulled_iterations)
        return q, _Evaluation(*self._solver.residual)

    # --- a trajectory -------------------------------------------------------------------------

    def track(self, trajectory, times, q_start=None, iterations_per_sample: Optional[int] = None) -> PostureTrack:
        """q_ref along a trajectory (paper 000 sec. 2.6), each sample warm-started at the previous one.

        Args:
            trajectory: anything with ``sample(times) -> (positions, velocities)`` and a
                ``rotation`` (None keeps the frame's orientation at ``q_start``), e.g. a
                :class:`~agonist.planning.FigureEight`.
            times: (N,) strictly increasing sample times [s].
            q_start: the initial guess for the first sample [rad] (default as :meth:`solve`);
                the first sample gets the full ``iterations`` budget.
            iterations_per_sample: the budget of every later sample, default
                ``self.iterations_per_sample``. Each sample iterates at least once, so the
                nullspace pull to the nominal posture keeps acting.

        Cost: 1.5 iterations per sample at 1 kHz, 2.4 at 100 Hz; the 17 s of paper 000's
        figure-of-8 at 1 kHz (17000 samples) on the LWR 4+ take about 0.35 s with dq_ref, about
        as long as MuJoCo's bare physics of that run (bench/bench_plan.py).

        Raises:
            UnreachableTargetError: a sample's residual stays above the tolerances (the message
                names the time and the target).
            ConfigError: bad times, or a q_start of the wrong size.
        """
        times = np.array(times, dtype=float).reshape(-1)
        if times.size == 0 or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise ConfigError(f"PosturalOptimizer.track: times must be finite and strictly increasing, got {times}")
        budget = (self.iterations_per_sample if iterations_per_sample is None
                  else self._budget("iterations_per_sample", iterations_per_sample))
        q = self._start("track", q_start)
        nominal = self._nominal_for(q)
        positions, velocities = trajectory.sample(times)
        rotation = self._target_rotation(trajectory.rotation, q)
        q, evaluation = self._solve(q, positions[0], rotation, nominal, self.iterations)
        if not self._accepted(evaluation):
            self._refuse_sample(times[0], positions[0], evaluation)
        joint_positions, jacobians = self._track_after_first(q, times, positions, rotation, nominal, budget)
        jacobians = np.concatenate([evaluation.jacobian[np.newaxis], jacobians])
        return PostureTrack(times, joint_positions, self._velocities(times, joint_positions, velocities, jacobians),
                            positions, rotation, self.frame)

    def _track_after_first(self, q_first, times, positions, rotation, nominal, budget: int):
        """q_ref (N, nv) [rad] and A (N - 1, rows, nv) of the samples after the first, from the
        first one's solution q_first; each sample pulls once by gamma_k = 1 - exp(-(t_k -
        t_{k-1}) / tau). Raises UnreachableTargetError at the first sample whose residual is not accepted."""
        pulls = -np.expm1(-np.diff(times) / self.nominal_time_constant)
        later_q, later_jacobians = self._solver.track(q_first, positions[1:], rotation, nominal, pulls, budget)
        if not self._solver.accepted:
            failed = len(later_q)
            self._refuse_sample(times[failed], positions[failed], _Evaluation(*self._solver.residual))
        joint_positions = np.concatenate([q_first[np.newaxis], later_q])
        return joint_positions, later_jacobians.reshape(len(later_q), self._solver.rows, self.robot.nv)

    def _refuse_sample(self, time: float, position: np.ndarray, evaluation: _Evaluation):
        raise UnreachableTargetError(f"PosturalOptimizer: target {_format(position)} at t = {time:.6g} s is "
                                     f"unreachable ({self._residual(evaluation)})")

    @staticmethod
    def _velocities(times, q, velocities, jacobians) -> np.ndarray:
        """dq_ref = A^+ v_ref + (I - A^+ A) dq_fd (see :class:`PostureTrack`) for all samples at
        once (A: (N, rows, nv)); the target's angular velocity is zero (constant orientation),
        and A is exact at the solution, where Jlog(I) = I."""
        finite_difference = np.gradient(q, times, axis=0) if times.size > 1 else np.zeros_like(q)
        task_velocity = np.zeros(jacobians.shape[:2])
        task_velocity[:, :3] = velocities
        inverse = np.linalg.pinv(jacobians, rcond=1e-6)
        mapped = _apply(inverse, task_velocity) + finite_difference
        return mapped - _apply(inverse, _apply(jacobians, finite_difference))


def _apply(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """matrices[k] @ vectors[k] for every k: (N, m, n) x (N, n) -> (N, m)."""
    return (matrices @ vectors[:, :, np.newaxis])[:, :, 0]


def task_references(robot: Robot, track: PostureTrack, frames: Sequence,
                    offsets: Optional[Mapping] = None) -> dict:
    """Every task's reference from the same posture (paper 000 sec. 2.6): forward kinematics of q_ref.

    Args:
        robot: the model (a private copy of its data is used).
        track: the joint reference, from :meth:`PosturalOptimizer.track`.
        frames: the frames (names or indices), e.g. ``["flange", "link4"]``.
        offsets: optional {frame: offset [m] in the frame's axes} for points fixed on frames.

    Returns:
        {frame: TaskReference(positions (N, 3), rotations (N, 3, 3), velocities (N, 6))}, the
        velocities J(q_ref) dq_ref [m/s; rad/s], world-aligned.
    """
    model = _private_copy(robot)
    offsets = {} if offsets is None else dict(offsets)
    unknown = [name for name in offsets if name not in frames]
    if unknown:
        raise ConfigError(f"task_references: offsets given for frames {unknown} that are not in frames {list(frames)}")
    frame_ids = [model.frame_id(frame) for frame in frames]
    points = [np.zeros(3) if offsets.get(frame) is None else vector("task_references", "offset", offsets[frame], 3, "m")
              for frame in frames]
    kinematics = frame_references(model.model, frame_ids, points, track.q, track.dq)
    return {frame: TaskReference(positions, rotations.reshape(-1, 3, 3), velocities)
            for frame, (positions, rotations, velocities) in zip(frames, kinematics)}

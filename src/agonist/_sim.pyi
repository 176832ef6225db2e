"""
The compiled simulation loop of agonist.sim.simulate (MuJoCo C API + the C++ control tree).
"""

from collections.abc import Sequence
from typing import Annotated

import numpy
from numpy.typing import NDArray

import agonist._core


MUJOCO_VERSION: int = 4001000

class Environment:
    """
    A force applied before every physics step, and the world's force sensor's reading of it.
    """

    def apply(self, model_address: int, data_address: int) -> None:
        """
        Adds the generalised force to qfrc_applied, at the kinematics of the last mj_step1 (or mj_forward).
        """

    def reading(self, model_address: int, data_address: int) -> float:
        """The force sensor's value [N or N m]."""

class JointSpringDamper(Environment):
    """
    tau = -(K (theta - theta_c) + D dtheta) on one hinge (unilateral: only for theta > theta_c, only pushing); reads that torque [N m].
    """

    def __init__(self, model_address: int, dof: int, qpos: int, stiffness: float, damping: float, contact_angle: float, unilateral: bool) -> None: ...

class RadialSpringDamper(Environment):
    """
    A point of a body pulled radially towards a vertical circle: -(K (r - R) + D dr/dt) r_hat; reads f_n = K (r - R) + D dr/dt [N].
    """

    def __init__(self, model_address: int, body: int, offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], center: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], radius: float, stiffness: float, damping: float) -> None: ...

class Loop:
    """
    simulate()'s loop over a world's mjModel and mjData (which the caller keeps alive).
    """

    def __init__(self, model_address: int, data_address: int, controller: agonist._core.Controller, rate: float, steps_per_tick: int, ticks: int, record_every: int = 1) -> None:
        """
        ticks control ticks at rate [Hz], the torque held over steps_per_tick mj_step calls, every record_every-th tick recorded.
        """

    def schedule_frame(self, task: agonist._core.FrameTask, periodic: bool, position: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], velocity: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], angular_velocity: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], repeat_from: int = 0, first_tick: int = 0) -> None:
        """
        Row k - first_tick of each part is set before tick k (periodic: past the last row, the rows from repeat_from again; one row: every tick; no rows: left alone).
        """

    def schedule_joints(self, task: agonist._core.JointTask, periodic: bool, position: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], velocity: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], repeat_from: int = 0, first_tick: int = 0) -> None: ...

    def set_sensors(self, start: int, delay: int, position_noise: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], velocity_noise: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], force_noise: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], held: Sequence[int]) -> None:
        """
        The sensors' draws for ticks [start, start + len(held)); run() stops where they end.
        """

    def add_push(self, body: int, start: float, duration: float, force: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], torque: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    def add_environment(self, environment: Environment, reads_force: bool) -> None:
        """
        A force before every physics step; the first with reads_force is the world's force sensor.
        """

    def set_obstacle_geoms(self, geoms: Sequence[int]) -> None: ...

    def continuous(self) -> None:
        """
        Runs without an end from now on: the columns keep the last rows as a ring (tick k's row is (k / record_every) mod the rows); before the first tick, with periodic or one-row schedules only.
        """

    def clear_targets(self) -> None:
        """Drops every target schedule: the tasks keep their last targets."""

    def run(self, count: int) -> int:
        """
        Runs up to count more ticks (without the GIL: other Python threads run meanwhile); returns the ticks completed in all.
        """

    @property
    def completed(self) -> int: ...

    @property
    def recorded(self) -> int:
        """The rows recorded so far."""

    @property
    def ticks(self) -> int: ...

    @property
    def is_continuous(self) -> bool: ...

    def columns(self) -> dict:
        """
        Every column the run records (recorded rows x width), views of the loop's storage.
        """

"""The simulation layer: MuJoCo worlds (the truth), sensors, pushes, the fixed-rate control loop
and its traces, held in memory. It never imports the control layer: the loop takes any object
with a ``torque(q, dq)`` method, and runs compiled (agonist._sim) when that object hands it a C++
tick."""

from agonist.sim.capsules import fit_capsules
from agonist.sim.live import LiveLoop, Snapshot
from agonist.sim.loop import physics_steps_per_tick, simulate, tick_times
from agonist.sim.perturbations import Hand, Push, random_pushes
from agonist.sim.sensors import Readings, SensorModel, SensorSchedule
from agonist.sim.targets import TargetSchedule
from agonist.sim.trace import Trace
from agonist.sim.world import Environment, JointSpringDamper, Obstacle, RadialSpringDamper, World

__all__ = ["Environment", "Hand", "JointSpringDamper", "LiveLoop", "Obstacle", "Push", "RadialSpringDamper", "Readings",
           "SensorModel", "SensorSchedule", "Snapshot", "TargetSchedule", "Trace", "World", "fit_capsules",
           "physics_steps_per_tick", "random_pushes", "simulate", "tick_times"]

"""Plants: what lies between a controller and the simulated arm, as a preset and its settings.

- ``papers``: the papers' simulations; the physics step divides the control period (4 steps a
  tick), ideal sensors, no delay, no gravity compensation by the arm.
- ``hardware``: what a real 1 kHz torque interface gives (libfranka, KUKA FRI's torque mode):
  0.25 ms physics at every control rate (the rate snapped to a whole number of steps), the arm's
  own exact gravity compensation added to the command, one tick of transport delay, white
  encoder noise 1e-5 rad and velocity noise 1e-3 rad/s, and torque saturation at the actuators.
  It counts the ticks on which the command changed faster than 1000 N m/s (libfranka refuses
  those and stops the arm) but does not limit them: limiting is the controller's output stage.

Units: SI, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace

from agonist.errors import ConfigError
from agonist.sim.sensors import SensorModel
from agonist.sim.world import World
from agonist.validation import non_negative, positive, vector, whole

PRESETS = ("papers", "hardware")

#: The command rate [N m/s per joint] above which libfranka refuses a torque command.
LIBFRANKA_TORQUE_RATE_LIMIT = 1000.0


@dataclass(frozen=True)
class Plant:
    """The plant's settings; ``Plant.preset(name, **changes)`` builds one.

    Args:
        preset: the preset the settings started from (``"papers"`` or ``"hardware"``).
        physics_timestep_s: the physics step [s]; 0 means the control period over
            ``physics_steps`` (the papers' simulations).
        physics_steps: physics steps per control period when ``physics_timestep_s`` is 0.
        robot_gravity_compensation: the arm adds its own exact g(q) to the command.
        delay_ticks: whole control ticks between a measurement and its use.
        position_noise: encoder noise, standard deviation [rad].
        velocity_noise: velocity noise, standard deviation [rad/s].
        drop_rate: probability in [0, 1) that a state packet is lost (the last one is reused).
        friction: joint friction (viscous [N m s/rad], Coulomb [N m]).
        refused_torque_rate: the command rate [N m/s] whose ticks are counted as refused.
    """

    preset: str = "papers"
    physics_timestep_s: float = 0.0
    physics_steps: int = 4
    robot_gravity_compensation: bool = False
    delay_ticks: int = 0
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    drop_rate: float = 0.0
    friction: Sequence[float] = field(default=(0.0, 0.0))
    refused_torque_rate: float = LIBFRANKA_TORQUE_RATE_LIMIT

    def __post_init__(self):
        owner = "Plant"
        if self.preset not in PRESETS:
            raise ConfigError(f"{owner}: preset must be one of {PRESETS}, got '{self.preset}'")
        non_negative(owner, "physics_timestep_s", self.physics_timestep_s, "s")
        whole(owner, "physics_steps", self.physics_steps, 1)
        whole(owner, "delay_ticks", self.delay_ticks, 0)
        friction = tuple(vector(owner, "friction", self.friction, 2, require_finite=False).tolist())
        if not all(math.isfinite(v) and v >= 0 for v in friction):
            raise ConfigError(f"{owner}: friction must be [viscous >= 0 N m s/rad, Coulomb >= 0 N m], "
                              f"got {list(friction)}")
        object.__setattr__(self, "friction", friction)
        positive(owner, "refused_torque_rate", self.refused_torque_rate, "N m/s")
        SensorModel(self.position_noise, self.velocity_noise, delay=self.delay_ticks, drop_rate=self.drop_rate)

    @classmethod
    def preset_named(cls, name: str, **changes) -> Plant:
        """The preset ``name`` with some settings changed (unknown names raise ConfigError)."""
        if name not in PRESETS:
            raise ConfigError(f"Plant: preset must be one of {PRESETS}, got '{name}'")
        base = cls() if name == "papers" else cls.hardware()
        known = set(asdict(base))
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ConfigError(f"Plant: unknown settings {unknown}; settings: {', '.join(sorted(known))}")
        return replace(base, **changes)

    @classmethod
    def hardware(cls) -> Plant:
        """The hardware-faithful preset (see the module docstring)."""
        return cls(preset="hardware", physics_timestep_s=0.25e-3, robot_gravity_compensation=True, delay_ticks=1,
                   position_noise=1e-5, velocity_noise=1e-3)

    def timing(self, rate: float) -> tuple[float, float]:
        """(control rate actually run [Hz], physics step [s]) for a requested ``rate`` [Hz]: with a
        fixed physics step the rate is snapped to a whole number of steps per tick (1000/3 Hz
        stays 1000/3 Hz at 0.25 ms: 12 steps); otherwise the step is period / physics_steps."""
        positive("Plant", "the control rate", rate, "Hz")
        if self.physics_timestep_s == 0.0:
            return float(rate), 1.0 / (rate * self.physics_steps)
        if rate * self.physics_timestep_s > 1.0 + 1e-9:
            raise ConfigError(f"Plant: physics_timestep_s = {self.physics_timestep_s:g} s is longer than the control "
                              f"period {1.0 / rate:g} s ({rate:g} Hz): the control would run at "
                              f"{1.0 / self.physics_timestep_s:g} Hz; give a physics step no longer than the period")
        steps = round(1.0 / (rate * self.physics_timestep_s))
        return 1.0 / (steps * self.physics_timestep_s), self.physics_timestep_s

    def world(self, model_path, rate: float, **world_options) -> World:
        """The simulated world for this plant at ``rate`` [Hz] (obstacles and environments as
        ``World`` takes them)."""
        _, timestep = self.timing(rate)
        return World(model_path, timestep=timestep, robot_gravity_compensation=self.robot_gravity_compensation,
                     friction=self.friction, **world_options)

    def sensors(self, seed: int = 0) -> SensorModel:
        """The sensors between the world and the controller."""
        return SensorModel(self.position_noise, self.velocity_noise, delay=self.delay_ticks,
                           drop_rate=self.drop_rate, seed=seed)

    def as_table(self) -> dict:
        """The settings as the ``[plant]`` table of a summary."""
        table = asdict(self)
        table["friction"] = list(self.friction)
        return table

"""The configuration schema: every field of every packaged experiment configuration, declared
once, with its type, its valid range, its unit and the values it may take. ``validate`` checks a
whole merged configuration against it, so that a typo or a finite-but-absurd value is refused
at its field, with the value and the range, before anything runs.

A field is looked up by its dotted path (``run.rate_hz``); the entries of a list of tables
(``obstacles``) by ``obstacles[].<key>``. A few paths mean different things in different
experiments (``case.nullspace``); ``SPECIFIC`` narrows those per packaged configuration.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Optional

from agonist._core import ConvergenceRule
from agonist.arm import models
from agonist.errors import ConfigError

#: Largest durations and periods the schema accepts [s]: an hour of simulated time.
LONGEST_S = 3600.0


@dataclass(frozen=True)
class Field:
    """What one configuration field accepts.

    Args:
        kind: ``"number"``, ``"integer"``, ``"bool"``, ``"text"``, ``"model"`` (a robot that
            :func:`agonist.arm.models.resolve` finds), ``"table"`` (a table whose
            entries the code that applies it checks) or ``"tables"`` (a list of tables, each
            checked by the ``<path>[].<key>`` fields).
        low, high: the range of a number; ``low_open`` / ``high_open`` exclude the bound.
        unit: the unit, for messages.
        choices: the values a text (or integer) field may take; empty: any.
        words: strings accepted in place of the whole value, standing for a value chosen later
            (``"auto"``, ``"preset"``, ``"full"``); ``item_words``: the same for each entry of a list.
        items: None for a single value; ``"any"`` for a non-empty list of values; ``"same"`` for a
            list as long as the packaged default; an int for a list of exactly that length.
        unique: a list's values must differ; ``ordered``: a list must not decrease.
        required: for the keys of a list of tables: the key must be there.
        why: the reason for the limit, added to a refusal (e.g. what an experiment supports).
    """

    kind: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    choices: tuple = ()
    words: tuple = ()
    item_words: tuple = ()
    items: Any = None
    unique: bool = False
    ordered: bool = False
    required: bool = False
    why: str = ""

    def describe(self, default: Any = None) -> str:
        """The valid values in words, e.g. ``a number in (0, 3600] s`` (``default``, the packaged
        value, gives the length of a ``"same"`` list)."""
        if self.kind == "tables":
            return "a list of tables"
        value = self._describe_value()
        if self.items is not None:
            count = str(self._length(default) or "one or more")
            extras = ", all different" if self.unique else ", not decreasing" if self.ordered else ""
            each = " or ".join([*(f'"{word}"' for word in self.item_words), value])
            value = f"a list of {count} values{extras}, each {each}"
        return " or ".join([*(f'"{word}"' for word in self.words), value])

    def _describe_value(self) -> str:
        if self.choices:
            return "one of " + ", ".join(_show(choice) for choice in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "table":
            return "a table"
        if self.kind == "text":
            return "a text"
        if self.kind == "model":
            return (f"a packaged model ({', '.join(models.names())}), an arm of example-robot-data "
                    f"({', '.join(models.ARMS)}; pip install 'agonist[robots]') or the path of a .urdf or MJCF "
                    f".xml file")
        noun = "a whole number" if self.kind == "integer" else "a number"
        if math.isinf(self.low) and math.isinf(self.high):
            return f"a finite {noun.split()[-1]}" + (f" [{self.unit}]" if self.unit else "")
        opening, closing = "(" if self.low_open else "[", ")" if self.high_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        return f"{noun} in {opening}{_show(self.low)}, {_show(self.high)}{closing}{unit}"

    def problem(self, value: Any, default: Any) -> Optional[str]:
        """Why ``value`` is refused (None if it is valid); ``default`` is the packaged value."""
        reason = self._problem(value, default)
        return reason if reason is None or not self.why else f"{reason} ({self.why})"

    def _problem(self, value: Any, default: Any) -> Optional[str]:
        if isinstance(value, str) and value in self.words:
            return None
        if self.items is None:
            return None if self._accepts(value) else self.describe()
        if not isinstance(value, list) or not value:
            return self.describe(default)
        expected = self._length(default)
        if (expected and len(value) != expected) or not all(self._accepts(item) for item in value) \
                or (self.unique and len({repr(item) for item in value}) != len(value)) \
                or (self.ordered and any(later < earlier for earlier, later in zip(value, value[1:]))):
            return self.describe(default)
        return None

    def _length(self, default: Any) -> Optional[int]:
        """The length a list must have (None: any length)."""
        if self.items == "same":
            return len(default) if isinstance(default, list) else None
        return self.items if isinstance(self.items, int) else None

    def _accepts(self, value: Any) -> bool:
        if isinstance(value, str) and value in (self.words if self.items is None else self.item_words):
            return True
        if self.kind == "bool":
            return isinstance(value, bool)
        if self.kind == "table":
            return isinstance(value, Mapping)
        if self.kind == "text":
            return isinstance(value, str) and (not self.choices or value in self.choices)
        if self.kind == "model":
            return isinstance(value, str) and _resolves(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.kind == "integer" and not isinstance(value, int):
            return False
        if self.choices:
            return value in self.choices
        if not math.isfinite(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below


def _resolves(name: str) -> bool:
    try:
        models.resolve(name)
    except ValueError:
        return False
    return True


def _show(value) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return f"{value:g}" if isinstance(value, float) else str(value)


def number(low=-math.inf, high=math.inf, unit="", *, low_open=False, high_open=False, **options) -> Field:
    return Field("number", low, high, low_open, high_open, unit, **options)


def positive(high, unit="", **options) -> Field:
    """A number in (0, high]."""
    return number(0.0, high, unit, low_open=True, **options)


def whole(low, high, unit="", **options) -> Field:
    return Field("integer", low, high, unit=unit, **options)


def choice(*values, **options) -> Field:
    kind = "integer" if all(isinstance(v, int) for v in values) else "text"
    return Field(kind, choices=values, **options)


def flag(**options) -> Field:
    return Field("bool", **options)


def text(**options) -> Field:
    return Field("text", **options)


RULES = tuple(ConvergenceRule.__members__)  # original, antagonist, continuous
LAWS = ("papers", "sampled-data")
COMPOSITIONS = ("superposition", "identity", "mass", "damping", "stiffness", "fic", "franka")
CONDITIONS = ("standard", "fast", "low_stiffness")
STIFFNESS = positive(1e6, "N/m or N m/rad")
GAIN_LIST = number(0.0, 1e6, "N/m or N m/rad", items="same")
DAMPING_LIST = number(0.0, 1e5, "N s/m or N m s/rad", items="same")


def _sigmoid(prefix: str, band_high: float) -> dict:
    """The five fields of a Sigmoid table (paper 000 Table 1): K0, x0, xb, F_max, S."""
    return {f"{prefix}stiffness": STIFFNESS, f"{prefix}linear_limit": positive(band_high, "m or rad"),
            f"{prefix}saturation": positive(band_high, "m or rad"),
            f"{prefix}max_force": positive(1e4, "N or N m"), f"{prefix}shape": positive(1e3)}


FIELDS: dict = {
    # the arms of paper 000 and paper 002
    "run.robot": Field("model"),
    "run.nominal_posture": number(-2 * math.pi, 2 * math.pi, "rad", items="any", words=("auto",)),
    "run.rate_hz": number(1.0, 1e4, "Hz"),
    "run.physics_steps": whole(1, 1000, "physics steps per tick"),
    "run.periods": whole(2, 1000, "periods"),
    "run.duration_s": positive(LONGEST_S, "s", words=("full",)),
    "run.ramp_s": number(0.0, 60.0, "s"),
    "run.seed": whole(0, 2**32 - 1),
    "run.rules": choice(*RULES, items="any", unique=True),
    "run.gravity_compensation": flag(),
    "run.revolutions": whole(2, 100, "revolutions"),
    "run.tool_offset_m": number(-0.5, 0.5, "m"),
    "run.q0_deg": number(-360.0, 360.0, "deg", items="same"),
    "run.initial_perturbation_rad": number(0.0, 0.5, "rad"),
    "run.position_noise_rad": number(0.0, 0.1, "rad"),
    "run.velocity_noise_rad_s": number(0.0, 10.0, "rad/s"),
    "run.expected_normal_force_n": number(0.0, 1e4, "N"),
    "obstacles": Field("tables"),
    "obstacles[].shape": choice("box", "capsule", "sphere", required=True),
    "obstacles[].size": positive(10.0, "m", items="any", required=True),
    "obstacles[].position": number(-10.0, 10.0, "m", items=3, required=True),
    "obstacles[].quaternion": number(-1e3, 1e3, items=4),
    "obstacles[].name": text(),
    "obstacles[].friction": number(0.0, 10.0),
    "obstacles[].collides": flag(),
    "zones": Field("tables"),
    "zones[].shape": choice("box", "sphere", "cylinder", required=True),
    "zones[].size": positive(10.0, "m", items="any", required=True),
    "zones[].position": number(-10.0, 10.0, "m", items=3, required=True),
    "zones[].quaternion": number(-1e3, 1e3, items=4),
    "zones[].keep_in": flag(),
    "zones[].name": text(),
    "zone_barrier.margin_m": positive(1.0, "m"),
    "zone_barrier.max_force_n": positive(1e4, "N"),
    "zone_barrier.target_margin_m": positive(1.0, "m", words=("auto",)),
    "zone_barrier.hysteresis_m": number(0.0, 1.0, "m"),
    "zone_barrier.target_blend_m": number(0.0, 1.0, "m"),
    "trajectory.kind": choice("figure8", "line"),
    "trajectory.speed": positive(10.0, "x the paper's speed"),
    "trajectory.peak_speed": positive(5.0, "m/s"),
    "trajectory.centre": number(-10.0, 10.0, "m", items=3, words=("auto",)),
    "trajectory.scale": positive(10.0, "x paper 000's path sizes", words=("auto",)),
    "end_effector.frame": text(),
    "end_effector.orientation": choice("rotation_vector", "euler_xyz"),
    **_sigmoid("end_effector.translation.", 1.0),
    **_sigmoid("end_effector.rotation.", math.pi),
    "elbow.frame": text(),
    **_sigmoid("elbow.translation.", 1.0),
    "gains.design": choice("table", "auto"),
    "gains.torque_share": number(0.0, 1.0, low_open=True),
    "gains.refuse_infeasible": flag(),
    "gains.bandwidth_hz": positive(1e3, "Hz", words=("auto",)),
    "plant.preset": choice("papers", "hardware"),
    "plant.physics_timestep_s": number(0.0, 0.01, "s", words=("preset",)),
    "plant.robot_gravity_compensation": flag(words=("preset",)),
    "plant.delay_ticks": whole(0, 1000, "ticks", words=("preset",)),
    "plant.position_noise": number(0.0, 0.1, "rad", words=("preset",)),
    "plant.velocity_noise": number(0.0, 10.0, "rad/s", words=("preset",)),
    "plant.drop_rate": number(0.0, 1.0, high_open=True, words=("preset",)),
    "plant.friction": number(0.0, 100.0, "N m s/rad, N m", items=2, words=("preset",)),
    "law.kind": choice(*LAWS),
    "law.hold_period_s": number(0.0, 1.0, "s"),
    "law.rest_band": number(0.0, 10.0, "m/s or rad/s", words=("auto",)),
    "law.rest_phase": choice("diverging", "unchanged"),
    "law.assumed_delay_ticks": whole(0, 1000, "ticks", words=("auto",)),
    "law.a_max": positive(10.0, words=("auto",)),
    "law.damping_translation": number(0.0, 1e4, "N s/m"),
    "law.damping_rotation": number(0.0, 1e3, "N m s/rad"),
    "law.max_torque_rate_nm_per_s": positive(1e6, "N m/s", words=("none",)),
    "law.rate_share": number(0.0, 1.0, low_open=True),
    "law.governor": flag(),
    "law.passivity_damping": number(0.0, 100.0),
    "posture.enabled": flag(),
    "franka.robot_ip": text(),
    "franka.realtime": choice("auto", "enforce", "ignore"),
    "franka.dry_run": flag(),
    "franka.collision_margin": number(1.0, 10.0, "x the tasks' peak torque and force"),
    "franka.velocity_margin": number(0.0, 1.0, "x the position-based velocity limits", low_open=True),
    "franka.move_speed_rad_s": positive(1.0, "rad/s"),
    "pushes.enabled": flag(),
    "pushes.body": text(),
    "pushes.mean_interval_s": positive(LONGEST_S, "s"),
    "pushes.magnitude_n": number(0.0, 1e4, "N", items=2, ordered=True),
    "pushes.duration_s": positive(60.0, "s", items=2, ordered=True),
    "pushes.direction": number(-1e3, 1e3, "", items=3, words=("random",)),
    "model_error.lengths": positive(10.0, "x the true lengths"),
    "model_error.masses": positive(10.0, "x the true masses"),
    "model_error.tool_offset_m": number(-0.5, 0.5, "m beyond the true tool point"),
    "stability.max_error_m": positive(10.0, "m"),
    "stability.max_growth": positive(1e6, "x the first period's RMSE"),
    "grid.laws": choice(*LAWS, items="any", unique=True),
    "grid.robot_gravity_compensation": flag(items="any", unique=True),
    "grid.obstacle": flag(),
    "grid.a_max": positive(10.0, item_words=("auto",), items="any", unique=True),
    # paper 002: the crank
    "task.radius_m": positive(0.5, "m"),
    "task.translation_stiffness": GAIN_LIST,
    "task.translation_damping": DAMPING_LIST,
    "task.rotation_stiffness": GAIN_LIST,
    "task.rotation_damping": DAMPING_LIST,
    "joints.stiffness": GAIN_LIST,
    "joints.damping": DAMPING_LIST,
    "joints.low_stiffness_factor_1d": positive(1.0),
    "joints.low_stiffness_factor_4d": positive(1.0),
    "conditions.standard_s": positive(LONGEST_S, "s a revolution"),
    "conditions.fast_s": positive(LONGEST_S, "s a revolution"),
    "constraint.radius_m": positive(0.5, "m"),
    "constraint.stiffness": number(0.0, 1e6, "N/m"),
    "constraint.damping": number(0.0, 1e5, "N s/m"),
    **_sigmoid("fic.translation.", 1.0),
    **_sigmoid("fic.rotation.", math.pi),
    "fic.translation_damping": number(0.0, 1e4, "N s/m"),
    "fic.rotation_damping": number(0.0, 1e3, "N m s/rad"),
    "fic.rest_band": number(0.0, 10.0, "m/s or rad/s"),
    "fic.law": choice(*LAWS),
    "case.composition": choice(*COMPOSITIONS),
    "case.nullspace": choice(0, 1, 4),
    "case.condition": choice(*CONDITIONS),
    "case.constrained": flag(),
    "case.trial": whole(0, 10**6),
    "sweep.compositions": choice(*COMPOSITIONS, items="any", unique=True),
    "sweep.nullspaces": choice(1, 4, items="any", unique=True),
    "sweep.conditions": choice(*CONDITIONS, items="any", unique=True),
    "sweep.constrained": flag(items="any", unique=True),
    "sweep.trials": whole(1, 1000, "trials"),
    "sweep.quick_trials": whole(1, 1000, "trials"),
    # the model-error study
    "study.crank_revolutions": whole(2, 100, "revolutions"),
    "study.figure8": flag(),
    "study.figure8_rule": choice(*RULES),
    "study.figure8_duration_s": positive(LONGEST_S, "s", words=("full",)),
    "errors.masses": positive(10.0, "x the true masses", items="any", unique=True),
    "errors.lengths": positive(10.0, "x the true lengths", items="any", unique=True),
    "errors.tool_offsets_m": number(-0.5, 0.5, "m beyond the true tool point", items="any", unique=True),
    "case.plant": choice("crank", "figure8"),
    "sweep.condition": choice(*CONDITIONS),
    "sweep.quick_condition": choice(*CONDITIONS),
    "sweep.quick_compositions": choice(*COMPOSITIONS, items="any", unique=True),
    # paper 002 Appendix B: the planar arm
    "run.period_s": positive(LONGEST_S, "s"),
    "run.x_m": number(-1.0, 1.0, "m"),
    "run.amplitude_m": number(0.0, 1.0, "m"),
    "gains.translation_stiffness": GAIN_LIST,
    "gains.rotation_stiffness": number(0.0, 1e6, "N m/rad"),
    "gains.joint_stiffness": GAIN_LIST,
    "gains.damping_ratio": number(0.0, 10.0, "s"),
    # paper 001: the rotary bench
    "run.control_periods_s": positive(1.0, "s", items="any", unique=True),
    "run.inertia": positive(1e4, "kg m^2"),
    "run.sigma": positive(1.0),
    "run.law": choice(*LAWS),
    "fic.linear_limit": positive(10.0, "rad"),
    "fic.saturation": positive(10.0, "rad"),
    "fic.max_force": positive(1e4, "N m"),
    "fic.shape": positive(1e3),
    "welded.stiffnesses": positive(1e6, "N m/rad", items="any"),
    "welded.desired_torques": positive(1e4, "N m", items="any"),
    "welded.environment_stiffness": number(0.0, 1e6, "N m/rad"),
    "welded.environment_damping": number(0.0, 1e5, "N m s/rad"),
    "contact.stiffness": positive(1e6, "N m/rad"),
    "contact.desired_torque": positive(1e4, "N m"),
    "contact.start_distance": number(0.0, 10.0, "rad"),
    "contact.environment_stiffnesses": number(0.0, 1e6, "N m/rad", items="any"),
    "contact.environment_dampings": number(0.0, 1e5, "N m s/rad", items="any"),
    "switch.stiffness": positive(1e6, "N m/rad"),
    "switch.peak_errors": positive(10.0, "rad", items="any"),
    "switch.duration_s": positive(LONGEST_S, "s"),
    "case.kind": choice("welded", "contact"),
    "case.rule": choice(*RULES),
    "case.control_period_s": positive(1.0, "s"),
    "case.stiffness": positive(1e6, "N m/rad"),
    "case.desired_torque": positive(1e4, "N m"),
    "case.environment_stiffness": number(0.0, 1e6, "N m/rad"),
    "case.environment_damping": number(0.0, 1e5, "N m s/rad"),
    "case.contact_angle": number(-10.0, 10.0, "rad"),
    # the fault suite
    "output_stage.max_torque_rate_nm_per_s": positive(1e5, "N m/s"),
    "output_stage.stale_ms": positive(1e3, "ms"),
    "output_stage.soft_start": flag(),
    "output_stage.hold_s": number(0.0, LONGEST_S, "s"),
    "output_stage.settle_s": positive(LONGEST_S, "s"),
    "fault.target_step_m": number(-1.0, 1.0, "m"),
    "fault.target_step_s": number(0.0, LONGEST_S, "s"),
    "fault.retune_factor": positive(100.0, "x the gains"),
    "fault.retune_s": number(0.0, LONGEST_S, "s"),
    "fault.frozen_s": number(0.0, LONGEST_S, "s"),
    "fault.nan_burst_s": number(0.0, LONGEST_S, "s"),
    "fault.nan_burst_ticks": whole(1, 10**6, "ticks"),
    "fault.stop_s": number(0.0, LONGEST_S, "s"),
    "fault.start": choice("planned", "stretched"),
    "fault.obstacle": choice("none", "forearm"),
    "shadow.settle_s": number(0.0, 10.0, "s"),
    "shadow.rmse_factor": number(1.0, 100.0),
    "suite.controllers": text(items="any", unique=True),
    "suite.limiter_budget": number(0.0, 1.0),
    "suite.energy_budget_j": number(0.0, 1e3, "J"),
    "suite.quick": text(items="any", unique=True),
    # the singularity study
    "trajectory.elbow_angle_rad": positive(math.pi / 2, "rad"),
    "franka.translation_stiffness": STIFFNESS,
    "franka.rotation_stiffness": STIFFNESS,
    "franka.nullspace_stiffness": STIFFNESS,
    "franka.pseudo_inverse_damping": positive(10.0),
    "franka.damping_ratio": number(0.0, 10.0),
    "singularity.cases": choice("line", "stretched", "upright", items="any", unique=True),
    "singularity.compositions": choice("superposition", "end_effector", "projection_identity", "projection_mass",
                                       "franka_example", "franka_table1", items="any", unique=True),
    "singularity.laws": choice(*LAWS, items="any", unique=True),
    "singularity.torque_rate_limits": positive(1e5, "N m/s", item_words=("none",), items="any", unique=True),
    "singularity.conditioning_stride": whole(1, 10**4, "ticks"),
    "singularity.quick_duration_s": positive(LONGEST_S, "s"),
    "output_stage.stall_error": positive(10.0, "m or rad"),
    "output_stage.stall_speed": number(0.0, 10.0, "rad/s"),
    "output_stage.stall_time": positive(60.0, "s"),
    "output_stage.sustained_limit_share": number(0.0, 1.0),
    "faults": Field("tables"),
    "faults[].name": text(required=True),
    "faults[].set": Field("table"),
    "faults[].expect": choice("ride_through", "safe_stop", "hold", required=True),
    "faults[].tracking_factor": number(1.0, 1e3, "x the fault-free RMSE"),
    "faults[].tracking_margin_mm": number(0.0, 1e4, "mm"),
    "faults[].reason": text(),
    "faults[].within_s": positive(10.0, "s"),
    "faults[].derivation": text(),
    "arms": Field("tables"),
    "arms[].name": text(required=True),
    "arms[].scale": positive(10.0, "x paper 000's path sizes", words=("auto",)),
    "arms[].gains": choice("table", "auto"),
    "hand_guiding.enabled": flag(),
    "hand_guiding.mass_kg": positive(1e3, "kg"),
    "hand_guiding.damping_n_s_per_m": positive(1e5, "N s/m"),
    "hand_guiding.stiffness_n_per_m": number(0.0, 1e5, "N/m"),
    "hand_guiding.engage_force_n": positive(1e4, "N"),
    "hand_guiding.release_force_n": positive(1e4, "N"),
    "hand_guiding.max_speed_m_per_s": positive(10.0, "m/s"),
    "hand_guiding.max_offset_m": positive(10.0, "m"),
    "hand_guiding.observer_gain_per_s": positive(1e4, "1/s"),
    "hand_guiding.bias_s": number(0.0, 10.0, "s"),
    "teach.grab_s": positive(60.0, "s"),
    "teach.waypoints_m": number(-2.0, 2.0, "m", items="any"),
    "teach.segment_s": positive(60.0, "s"),
    "teach.still_s": number(0.0, 60.0, "s"),
    "teach.after_s": positive(60.0, "s"),
    "teach.hand_stiffness_n_per_m": positive(1e5, "N/m"),
    "teach.hand_damping_n_s_per_m": number(0.0, 1e4, "N s/m"),
    "new_law.rule": choice(*RULES),
    "new_law.max_torque_rate_nm_per_s": positive(1e6, "N m/s"),
    "new_law.passivity_damping": number(0.0, 100.0),
    "new_law.gains": choice("table", "auto"),
    "new_law.duration_s": positive(LONGEST_S, "s", words=("full",)),
    "controllers": Field("tables"),
    "controllers[].name": text(required=True),
    "controllers[].label": text(),
    "controllers[].composition": choice("fic", "franka", "joint_impedance", required=True),
    "controllers[].set": Field("table"),
    "controllers[].match": text(),
    "controllers[].translation_stiffness": positive(1e6, "N/m"),
    "controllers[].rotation_stiffness": positive(1e5, "N m/rad"),
    "controllers[].damping_ratio": number(0.0, 10.0),
    "controllers[].nullspace_stiffness": positive(1e5, "N m/rad"),
    "controllers[].pseudo_inverse_damping": positive(10.0),
    "controllers[].joint_stiffness": positive(1e6, "N m/rad", items="any"),
}

#: Paths whose meaning depends on the packaged configuration (its name, e.g. "crank").
#: The packaged KUKA models, for the studies written on their sites (flange, elbow) and postures.
PACKAGED_ARM = choice(*models.names(), why="this study is written for the packaged KUKA models (their flange and "
                      "elbow sites and postures); figure8, line, figure8-hardware and faults take any arm")
SPECIFIC: dict = {
    "crank": {"case.nullspace": choice(1, 4), "run.robot": PACKAGED_ARM},
    "model_error": {"case.nullspace": choice(1, 4), "run.robot": PACKAGED_ARM},
    "singularity": {"run.robot": choice("kuka_lwr4", why="the line to the boundary starts at the LWR 4+'s "
                                        "figure-of-8 posture and is measured on its shoulder, elbow and wrist")},
    "planar": {"case.nullspace": choice(0, 1)},
    "zones": {"run.robot": choice("kuka_lwr4", why="the keep-out box is placed across the LWR 4+'s figure-of-8"),
              "zones[].shape": choice("box", required=True, why="the zones experiment's keep-out zone is a box, "
                                      "drawn and measured in MuJoCo")},
}

#: Sigmoid tables whose band must be ordered: 0 < linear_limit < saturation.
SIGMOID_TABLES = ("end_effector.translation", "end_effector.rotation", "elbow.translation", "fic.translation",
                  "fic.rotation", "fic")


def field(path: str, config_name: Optional[str] = None) -> Optional[Field]:
    """The declaration of a dotted path (for ``config_name``'s configuration), or None."""
    return SPECIFIC.get(config_name, {}).get(path) or FIELDS.get(path)


def refuse(source: str, path: str, value: Any, reason: str) -> ConfigError:
    """The one-line error every refusal uses: source, field, value and what is valid."""
    return ConfigError(f"{source}: field '{path}' = {_shown(value)}: must be {reason}")


def _shown(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_shown(item) for item in value) + "]"
    if isinstance(value, float):
        large_or_tiny = math.isfinite(value) and value != 0 and not 1e-4 <= abs(value) < 1e6
        return f"{value:.6g}" if large_or_tiny else repr(value)
    return repr(value) if not isinstance(value, dict) else "{" + ", ".join(
        f"{key} = {_shown(item)}" for key, item in value.items()) + "}"


def validate(config: Mapping, defaults: Mapping, source: str, config_name: Optional[str] = None) -> dict:
    """Checks every field of a merged ``config`` (whose packaged defaults are ``defaults``)
    against the schema and returns it; the first field refused raises a one-line ConfigError
    naming the source, the field, the value and the valid range."""
    _check_table(config, defaults, source, config_name, "")
    for table in SIGMOID_TABLES:
        _check_band(config, table, source)
    return dict(config)


def _check_table(table: Mapping, defaults: Mapping, source: str, config_name, prefix: str) -> None:
    for key, value in table.items():
        path = f"{prefix}{key}"
        default = defaults.get(key) if isinstance(defaults, Mapping) else None
        if isinstance(value, Mapping) and field(path, config_name) is None:
            _check_table(value, default or {}, source, config_name, f"{path}.")
            continue
        declared = field(path, config_name)
        if declared is None:
            raise ConfigError(f"{source}: field '{path}' is not declared in the configuration schema")
        if declared.kind == "tables":
            _check_tables(path, value, source, config_name)
            continue
        reason = declared.problem(value, default)
        if reason is not None:
            raise refuse(source, path, value, reason)


def _check_tables(path: str, value: Any, source: str, config_name) -> None:
    """A list of tables (``obstacles``): each entry's keys by the ``<path>[].<key>`` fields."""
    if not isinstance(value, list) or not all(isinstance(entry, Mapping) for entry in value):
        raise refuse(source, path, value, "a list of tables ([[...]] in TOML)")
    keys = {name.split("[].", 1)[1]: spec for name, spec in FIELDS.items() if name.startswith(f"{path}[].")}
    for index, entry in enumerate(value):
        here = f"{path}[{index}]"
        for key in entry:
            if key not in keys:
                raise ConfigError(f"{source}: unknown field '{here}.{key}'; fields here: {', '.join(keys)}")
        for key, spec in keys.items():
            if key not in entry:
                if spec.required:
                    raise ConfigError(f"{source}: field '{here}.{key}' is missing: it must be {spec.describe()}")
                continue
            reason = spec.problem(entry[key], None)
            if reason is not None:
                raise refuse(source, f"{here}.{key}", entry[key], reason)


def _check_band(config: Mapping, path: str, source: str) -> None:
    table: Any = config
    for part in path.split("."):
        table = table.get(part) if isinstance(table, Mapping) else None
    if not isinstance(table, Mapping) or "saturation" not in table or "linear_limit" not in table:
        return
    if not table["saturation"] > table["linear_limit"]:
        raise refuse(source, f"{path}.saturation", table["saturation"],
                     f"> {path}.linear_limit ({_show(table['linear_limit'])}): the band x0 < xb")

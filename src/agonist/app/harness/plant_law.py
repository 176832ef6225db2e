"""The ``[plant]`` and ``[law]`` tables of an experiment's configuration, read into the library's
:class:`~agonist.sim.plant.Plant` and :class:`~agonist.design.sampled_data.SampledDataLaw`, and
written back as run (every summary records both)."""

from __future__ import annotations

import math
from typing import Optional

from agonist.control import OutputStage
from agonist.design.sampled_data import SampledDataLaw
from agonist.errors import ConfigError
from agonist.sim.plant import Plant

LAW_KINDS = ("papers", "sampled-data")
#: v_rest of the public implementation of paper 000 [m/s, rad/s]: the papers' law's "auto".
PAPERS_REST_BAND = 1e-2


def plant_from(table: dict) -> Plant:
    """The plant of a ``[plant]`` table: its preset, with every field that is not "preset"."""
    changes = {name: value for name, value in table.items() if name != "preset" and value != "preset"}
    try:
        return Plant.preset_named(table["preset"], **changes)
    except TypeError as error:
        raise ConfigError(f"plant: {error}") from error


def output_stage_from(table: dict, rate: float, plant: Plant, **options) -> OutputStage:
    """The output stage of an ``[output_stage]`` table at ``rate`` [Hz] in front of ``plant`` (whose
    own gravity compensation the safe mode relies on or replaces); ``options`` are further
    OutputStage arguments. The watchdog waits ``stale_ms``, at least 10 ticks; ``hold_s`` and
    ``settle_s``, where the table has them, time the safe mode's hold and settle."""
    stale_ticks = max(10, math.ceil(table["stale_ms"] * 1e-3 * rate - 1e-9))
    timing = {name: table[key] for name, key in (("hold_time", "hold_s"), ("settle_time", "settle_s")) if key in table}
    return OutputStage(rate_hz=rate, max_torque_rate=table["max_torque_rate_nm_per_s"], stale_ticks=stale_ticks,
                       soft_start=table["soft_start"], interface_compensates_gravity=plant.robot_gravity_compensation,
                       **timing, **options)


def law_kind(table: dict) -> str:
    kind = table["kind"]
    if kind not in LAW_KINDS:
        raise ConfigError(f"law.kind must be one of {LAW_KINDS}, got '{kind}'")
    return kind


def sampled_data_law(table: dict, plant: Plant, period: float) -> Optional[SampledDataLaw]:
    """The SampledDataLaw of a ``[law]`` table with kind "sampled-data" (None for "papers"):
    "auto" takes the plant's delay and sizes a_max and v_rest from the plant's noise."""
    if law_kind(table) == "papers":
        return None

    def chosen(name, auto):
        return auto if table[name] == "auto" else table[name]

    return SampledDataLaw(period=period, assumed_delay_ticks=chosen("assumed_delay_ticks", plant.delay_ticks),
                          max_gain=chosen("a_max", None), position_noise=plant.position_noise,
                          velocity_noise=plant.velocity_noise, rest_band=chosen("rest_band", None),
                          damping_translation=table["damping_translation"], damping_rotation=table["damping_rotation"],
                          rest_phase=table["rest_phase"], max_torque_rate=chosen_rate(table),
                          rate_share=table["rate_share"], governor=table["governor"],
                          passivity_damping=table["passivity_damping"])


def chosen_rate(table: dict) -> Optional[float]:
    """The ``[law]`` table's r_max [N m/s] for the rate bound, None for "none"."""
    value = table["max_torque_rate_nm_per_s"]
    return None if value == "none" else float(value)


def papers_options(table: dict, kinds) -> dict:
    """The FractalImpedance options of the papers' law for axes of ``kinds`` ("translation" or
    "rotation" each): v_rest (auto: 0.01), the rest phase, D per axis kind and the optional
    hold. Under the sampled-data law these are the starting point the law then resizes."""
    rest_band = PAPERS_REST_BAND if table["rest_band"] == "auto" else table["rest_band"]
    damping = [table["damping_translation"] if kind == "translation" else table["damping_rotation"] for kind in kinds]
    hold = table["hold_period_s"] if law_kind(table) == "papers" else 0.0
    return dict(rest_band=rest_band, rest_phase=table["rest_phase"], damping=damping, hold_period=hold)


def tables_as_run(plant: Plant, rate: float, law_table: dict, report=None) -> dict:
    """``{"plant": ..., "law": ...}`` as the run used them: the plant's settings with the actual
    rate and physics step, the law's table with what the sampled-data law sized."""
    actual_rate, timestep = plant.timing(rate)
    plant_table = {**plant.as_table(), "physics_timestep_s": timestep, "control_rate_hz": actual_rate}
    law = dict(law_table)
    if report is not None:
        summary = report.as_dict()
        law.update(assumed_delay_ticks=report.law.assumed_delay_ticks, feasible=report.feasible,
                   loop_gain_before=report.loop_gain_before, loop_gain_after=report.loop_gain_after,
                   axes=summary["axes"], rate_bound=summary["rate_bound"], rate_binding=summary["binding"])
    return {"plant": plant_table, "law": law}

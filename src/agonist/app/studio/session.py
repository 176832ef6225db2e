"""The studio's simulated arm: paper 000's arm and tasks on the hardware plant behind the output
stage (the fault suite's configuration), run live by :class:`agonist.sim.live.LiveLoop`, with
the controls the page offers. Every control is a method here, so that a script, a test and the
page drive the same thing; each change is checked as a configuration is (the schema, then the
sampled-data law) before it reaches the loop, and is logged with its simulated time."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np

from agonist.app import registry
from agonist.app.analysis import torque_rate_summary
from agonist.app.harness import arm_on_path
from agonist.app.harness.plant_law import output_stage_from, plant_from
from agonist.app.outputs import write_text
from agonist.app.reports import figures
from agonist.app.reports.html_report import write_report
from agonist.app.runs import write_run
from agonist.arm.robot import Robot
from agonist.control import Controller
from agonist.errors import ConfigError
from agonist.sim import TargetSchedule
from agonist.sim.live import LiveLoop, Snapshot

#: The laws the page offers, as configuration fields (the fault suite's controllers).
LAWS = {
    # "Compliant at the interface": the continuous rule, the rate bound at 1000 N m/s, D = K_0 T / 2
    "interface": {"law.kind": "sampled-data", "law.max_torque_rate_nm_per_s": 1000.0, "law.passivity_damping": 1.0,
                  "posture.enabled": True},
    "sampled-data": {"law.kind": "sampled-data"},  # Table 1's profiles, bands widened for the sampled loop
    "papers": {"law.kind": "papers"},  # F(e) as the papers evaluate it
}
#: The rule each law starts with.
DEFAULT_RULES = {"interface": "continuous", "sampled-data": "antagonist", "papers": "antagonist"}
#: The profile fields a gain change may set, with their page labels' units.
GAIN_FIELDS = ("stiffness", "linear_limit", "saturation", "max_force")
#: The paths the end-effector may follow ("hold": stay at the target given last).
PATHS = ("hold", "path")


@dataclass
class Event:
    """One thing done to the run: at simulated time ``time`` [s], ``what`` in words."""

    time: float
    what: str


@dataclass
class StudioSettings:
    """What a session is built from (the ``agonist studio`` options)."""

    robot: str = "kuka_lwr4"  #: a packaged model, an arm of example-robot-data, or a .urdf / MJCF path
    gains: str = "table"  #: "table" (Table 1's profiles) or "auto" (designed for the arm and rate)
    plant: str = "hardware"  #: "hardware" or "papers"
    law: str = "interface"  #: one of LAWS
    rule: Optional[str] = None  #: the convergence rule (default: the law's, DEFAULT_RULES)
    trajectory: str = "figure8"  #: the path the tasks follow on "path": "figure8" or "line" (paper 000's)
    obstacle: bool = False  #: the fault suite's box under the forearm
    hand_guiding: bool = False  #: the end-effector's admittance on the force observer's estimate
    history: float = 30.0  #: seconds of the run kept for "Save run" [s]
    paced: bool = True  #: at the wall clock's speed
    overrides: dict = field(default_factory=dict)  #: dotted configuration fields set on top

    def __post_init__(self):
        if self.law not in LAWS:
            raise ConfigError(f"studio: law must be one of {', '.join(LAWS)}, got '{self.law}'")
        if self.gains not in ("table", "auto"):
            raise ConfigError(f"studio: gains must be 'table' or 'auto', got '{self.gains}'")
        if self.plant not in ("hardware", "papers"):
            raise ConfigError(f"studio: plant must be 'hardware' or 'papers', got '{self.plant}'")
        if self.trajectory not in ("figure8", "line"):
            raise ConfigError(f"studio: trajectory must be 'figure8' or 'line', got '{self.trajectory}'")


def studio_config(settings: StudioSettings) -> dict:
    """The fault suite's configuration with the settings' law, rule, arm, gains and plant (checked)."""
    rule = settings.rule or DEFAULT_RULES[settings.law]
    overrides = {**LAWS[settings.law], "run.rules": [rule], "plant.preset": settings.plant,
                 "gains.design": settings.gains, "trajectory.kind": settings.trajectory,
                 "hand_guiding.enabled": settings.hand_guiding}
    if settings.robot != "kuka_lwr4":
        overrides.update({"run.robot": settings.robot, "end_effector.frame": "auto", "elbow.frame": "auto"})
    return registry.resolve("faults", {**overrides, **settings.overrides})


class Session:
    """A live simulated arm and its controls (see the module docstring); :meth:`start` runs it."""

    #: What the page offers on it (a Franka's session offers less).
    controls = frozenset({"law", "path", "reset", "gains", "faults", "save", "targets", "stop"})
    #: The plots the page draws (agonist.app.studio.page.PLOTS).
    plots = ("error", "rate", "energy", "phase")

    def __init__(self, settings: Optional[StudioSettings] = None):
        self.settings = settings or StudioSettings()
        self.events: list = []
        self.live: Optional[LiveLoop] = None
        self._build(studio_config(self.settings))

    # the run

    def _build(self, config: dict) -> None:
        config, plan_ = arm_on_path.plan_arm(config)
        if self.settings.obstacle:
            from agonist.app.studies.faults import forearm_box

            config["obstacles"] = [forearm_box(config, plan_)]
        rule = config["run"]["rules"][0]
        setup = arm_on_path.prepare_rule(config, plan_, rule)
        stage = output_stage_from(config["output_stage"], plan_.rate, plant_from(config["plant"]))
        self.config, self.plan, self.setup = config, plan_, setup
        self.controller = Controller(setup.controller, output_stage=stage)
        self.tasks, self.world, self.initial_q = setup.tasks, setup.world, setup.initial_q
        if self.settings.hand_guiding:
            self._guide_by_hand()
        self.path_targets = [_cycle_after_ramp(schedule, plan_, config) for schedule in setup.targets]
        self.live = LiveLoop(setup.world, self.controller, plan_.rate, setup.initial_q, sensors=setup.sensors,
                             targets=[_first_row(schedule) for schedule in setup.targets],
                             history=self.settings.history, paced=self.settings.paced)
        self.path = "hold"
        self._log(f"built: {self.describe()}")

    def _guide_by_hand(self) -> None:
        """Hand guiding (docs/guide/hand-guiding.md) as ``agonist reproduce teach`` runs it: the
        configuration's ``[hand_guiding]`` admittance on the end-effector (set as the controller
        was built) reads the force the controller's momentum observer estimates, its bias learnt
        over the first ``bias_s`` with the arm left alone. A push on the flange then moves the
        target, and the arm stays where it was put."""
        table = self.config["hand_guiding"]
        self.controller.set_force_observer(self.tasks["end_effector"], gain=table["observer_gain_per_s"],
                                           bias_time=table["bias_s"])

    def describe(self) -> str:
        """The run in one line: arm, plant, law, rule, obstacle, hand guiding."""
        config = self.config
        return (f"{config['run']['robot']} on the {config['plant']['preset']} plant, the {self.settings.law} law "
                f"({config['law']['kind']}), rule {config['run']['rules'][0]}, gains {config['gains']['design']}"
                + (", an obstacle under the forearm" if self.settings.obstacle else "")
                + (", guided by hand" if self.settings.hand_guiding else ""))

    def start(self) -> Session:
        self.live.start()
        return self

    def close(self) -> None:
        if self.live is not None:
            self.live.stop()

    def __enter__(self) -> Session:
        return self.start()

    def __exit__(self, *_exc) -> None:
        self.close()

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        snapshot = self.live.latest()
        return snapshot.time if snapshot is not None else 0.0

    def snapshot(self) -> Optional[Snapshot]:
        return self.live.latest()

    @property
    def snapshots(self):
        """The loop's last snapshots (a deque the loop appends to; copy it with list() to read it)."""
        return self.live.snapshots

    def reset(self, **changes) -> None:
        """Rebuilds the run from the start with ``changes`` to the settings (law, rule, robot,
        gains, plant, trajectory, obstacle, hand_guiding, overrides); the events log starts again. A change
        that fails to build raises, and the previous settings run again from the start."""
        settings, previous = replace(self.settings, **changes), self.settings
        config = studio_config(settings)  # a refused change leaves the running session as it was
        running = self.live is not None and self.live.running
        self.close()
        self.settings, self.events = settings, []
        try:
            self._build(config)
        except Exception:  # one that fails to build (an arm, an obstacle): the previous run again
            self.settings = previous
            self._build(studio_config(previous))
            raise
        finally:
            if running:
                self.start()

    def _log(self, what: str) -> None:
        self.events.append(Event(self.time if self.live is not None else 0.0, what))

    # the controls

    def gains(self, task: str, kind: str) -> dict:
        """The configuration's profile of ``task`` ("end_effector", "elbow") for ``kind``
        ("translation", "rotation"): the fields before the sampled-data law sizes them."""
        return gains_of(self.config, task, kind)

    def set_gains(self, task: str, kind: str, **fields) -> str:
        """Retunes every axis of ``kind`` of ``task``: fields of GAIN_FIELDS (stiffness K_0 [N/m
        or N m/rad], linear_limit x_0 and saturation x_b [m or rad], max_force F_max [N or N m]).
        The change is checked as a configuration (ConfigError naming the field and the value),
        then sized by the run's law; an axis the law finds infeasible refuses it with the
        reason. Returns the law's verdict in words."""
        candidate, sized, verdict = checked_gains(self.config, self.plan, "faults", task, kind, fields)
        self.live.submit(lambda: retune(self.tasks[task], sized, kind)).result(timeout=5.0)
        self.config = candidate
        change = ", ".join(f"{name} = {value:g}" for name, value in fields.items())
        self._log(f"gains: {task}.{kind} {change} ({verdict})")
        return verdict

    def push(self, link: str, force, duration: float = 0.3) -> None:
        """A world-frame force [N] on the body ``link`` for ``duration`` [s], from now."""
        self.live.push(link, force, duration).result(timeout=5.0)
        self._log(f"push: {np.round(np.asarray(force, float), 1).tolist()} N on {link} for {duration:g} s")

    def links(self) -> list:
        """The bodies a push may act on (the arm's, from its base)."""
        world = self.setup.world
        return [world.model.body(i).name for i in range(1, world.model.nbody) if world.model.body(i).name]

    def freeze(self) -> None:
        """The fault "frozen state": from now on no new state reaches the controller."""
        sensors = self.live.sensors
        self.live.submit(lambda: setattr(sensors, "frozen_from", max(1, self.live.ticks))).result(timeout=5.0)
        self._log("frozen state: no new state from now on")

    def drop(self, rate: float = 0.2) -> None:
        """The fault "dropped packets": each state packet is lost with probability ``rate`` in
        [0, 1) from now on (0 ends it)."""
        if not 0.0 <= rate < 1.0:
            raise ConfigError(f"studio: the drop rate must be in [0, 1), got {rate!r}")
        sensors = self.live.sensors
        self.live.submit(lambda: setattr(sensors, "drop_rate", float(rate))).result(timeout=5.0)
        self._log(f"dropped packets: {rate:.0%} of the state packets lost")

    def step_target(self, offset=(0.0, 0.1, 0.0)) -> None:
        """The fault "target step": the end-effector's target jumps by ``offset`` [m] (world
        frame); the run holds it there (a running path stops)."""
        task = self.tasks["end_effector"]
        offset = np.asarray(offset, dtype=float)
        self.follow("hold")
        self.live.submit(lambda: task.set_target_position(task.target_position + offset)).result(timeout=5.0)
        self._log(f"target step: {np.round(offset, 3).tolist()} m")

    def move_target(self, task: str, position, rotation=None) -> None:
        """Sets ``task``'s target: a position [m] (world frame), and a 3 x 3 rotation for the
        end-effector (None keeps it); the run holds it there (a running path stops)."""
        live_task = self.tasks[task]
        position = np.asarray(position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ConfigError(f"studio: {task}'s target position must be 3 finite numbers [m], got {position}")
        self.follow("hold")

        def move() -> None:
            live_task.set_target_position(position)
            if rotation is not None:
                live_task.set_target_rotation(np.asarray(rotation, dtype=float))

        self.live.submit(move).result(timeout=5.0)

    def follow(self, path: str) -> None:
        """``"path"``: the tasks follow the planned path (the figure-of-8 or line of the
        configuration), periodic from its first period; ``"hold"``: each keeps its target."""
        if path not in PATHS:
            raise ConfigError(f"studio: path must be one of {', '.join(PATHS)}, got '{path}'")
        if path == self.path:
            return
        self.live.follow(self.path_targets if path == "path" else []).result(timeout=5.0)
        self.path = path
        self._log(f"path: {path}")

    def stop(self) -> None:
        """The stop button (docs/guide/stop-and-hold.md): the output stage holds the arm, then
        settles; a running path stops, so that the tasks' errors stay the arm's from where it held."""
        self.follow("hold")
        self.live.submit(self.controller.stop).result(timeout=5.0)
        self._log("stop button")

    def status(self) -> dict:
        """The output stage's state: fault reason, safe phase, limiter ticks, stalled; and the loop's."""
        counts, status = self.controller.output_stage_counts, self.controller.status
        snapshot = self.live.latest()
        return {"fault": self.controller.fault_reason.name, "safe_phase": self.controller.safe_phase.name,
                "rate_limited_ticks": counts["rate_limited"], "saturated_ticks": counts["saturated"],
                "stalled": bool(status["stalled"]), "limiter_active": bool(status["limiter_active"]),
                "ticks": self.live.ticks, "time_s": self.time,
                "lateness_s": snapshot.lateness if snapshot is not None else 0.0,
                "loop_error": None if self.live.error is None else repr(self.live.error)}

    def save(self, out) -> Path:
        """Writes the recorded run (the last ``history`` seconds) as ``agonist reproduce`` writes a
        run: trace.parquet, summary.json and a figure (error, torque rate, energy, with the
        events) in ``out/run``, report.md and report.html in ``out``; returns report.html's path."""
        out = Path(out)
        started = time.monotonic()
        trace = self.live.trace().result(timeout=30.0)
        rate = self.plan.rate
        metrics = {**torque_rate_summary(trace["torque_command"], trace["time"], rate, trace["time"][0]),
                   **{f"rms_error_{name}_mm": _rms_mm(trace[f"task.{name}.error"][:, :3])
                      for name in ("end_effector", "elbow") if f"task.{name}.error" in trace},
                   **self.status(), "events": [event.__dict__ for event in self.events]}
        files = [write_run(out / "run", trace, self.config, metrics),
                 figures.studio_figure(out / "run" / "studio.png", trace, self.events)]
        report = _report(self, trace, metrics)
        write_text(out / "report.md", report)
        return write_report(out, "studio", report, files, self.config, command="agonist studio",
                            elapsed_s=time.monotonic() - started)


def gains_of(config: dict, task: str, kind: str) -> dict:
    """A copy of the configuration's profile of ``task`` ("end_effector", "elbow") for ``kind``
    ("translation", "rotation"): the fields before the sampled-data law sizes them."""
    table = config.get(task, {}).get(kind) if task in ("end_effector", "elbow") else None
    if not isinstance(table, dict):
        raise ConfigError(f"studio: no {kind} profile on task '{task}' (end_effector: translation, rotation; "
                          f"elbow: translation)")
    return dict(table)


def checked_gains(config: dict, plan_, experiment: str, task: str, kind: str, fields: dict) -> tuple:
    """A gain change checked as ``agonist run`` checks a configuration: the fields named, the
    schema's ranges (ConfigError with the field and the value), then the controller built and
    sized by the configuration's law, refused where the law finds an axis infeasible. Returns
    (the configuration with the change, the sized task, the law's verdict in words)."""
    unknown = sorted(set(fields) - set(GAIN_FIELDS))
    if unknown:
        raise ConfigError(f"studio: unknown gain field(s) {', '.join(unknown)}; use {', '.join(GAIN_FIELDS)}")
    gains_of(config, task, kind)
    overrides = {f"{task}.{kind}.{name}": float(value) for name, value in fields.items()}
    candidate = registry.merge_overrides({**config, "gains": {**config["gains"], "design": "table"}}, overrides,
                                         source="studio", experiment=registry.get(experiment))
    robot = Robot.load(plan_.arm.path)
    ee, elbow, _tree, report, _posture = arm_on_path.build_controller(candidate, robot, candidate["run"]["rules"][0],
                                                                      plan_, plant_from(candidate["plant"]))
    if report is not None and not report.feasible:
        reasons = [f"{axis.task} {axis.axis}: {axis.saturation_reason}" for axis in report.axes if not axis.feasible]
        raise ConfigError(f"studio: {task}.{kind} refused by the sampled-data law: {'; '.join(reasons)}")
    verdict = "sized by the sampled-data law" if report is not None else "the papers' law: as given"
    return candidate, {"end_effector": ee, "elbow": elbow}[task], verdict


def retune(live_task, sized_task, kind: str) -> None:
    """Every ``kind`` axis of ``live_task``'s FIC takes ``sized_task``'s profile and options (the
    damping, rest band and restart the law chose): FractalImpedance.retune, no allocation."""
    for axis, axis_kind in enumerate(live_task.axis_kinds):
        if axis_kind != kind:
            continue
        options = sized_task.law.options(axis)
        live_task.law.retune(axis, sized_task.law.profiles[axis])
        live_task.law.configure(axis, damping=options.damping, rest_band=options.rest_band,
                                restart_time=options.restart_time, restart_rate=options.restart_rate)


def _first_row(schedule: TargetSchedule) -> TargetSchedule:
    """The schedule's first target, held still (the arm starts at rest on the path's start)."""
    parts = {name: part[:1] for name, part in schedule.parts().items()}
    for name in ("velocity", "angular_velocity"):
        if name in parts:
            parts[name] = np.zeros_like(parts[name])
    return TargetSchedule(schedule.task, **parts)


def _cycle_after_ramp(schedule: TargetSchedule, plan_, config: dict) -> TargetSchedule:
    """The schedule's rows from the start at rest through the start-up ramp, then its periods over
    and over (the path starts where the arm holds, and turns no corner at its wrap)."""
    ramp = int(round(config["run"]["ramp_s"] * plan_.rate))
    return TargetSchedule(schedule.task, periodic=True, repeat_from=ramp, **schedule.parts())


def _rms_mm(error: np.ndarray) -> float:
    """The root mean square of an error's norm [mm] (error in m, N x 3)."""
    return round(1e3 * float(np.sqrt(np.mean(np.sum(error**2, axis=1)))), 3)


def _report(session: Session, trace, metrics: dict) -> str:
    """The saved run's report.md: what ran, what was done to it, and its numbers."""
    lines = ["## agonist studio: a saved run", "", session.describe() + ".", "",
             f"{len(trace)} ticks at {session.plan.rate:g} Hz, "
             f"t = {trace['time'][0]:.3f} .. {trace['time'][-1]:.3f} s.",
             "", "| metric | value |", "|---|---|"]
    for key in ("max_torque_rate_nm_per_s", "p99_torque_rate_nm_per_s", "refused_ticks", "fault", "safe_phase",
                "rate_limited_ticks", "saturated_ticks", "stalled"):
        lines.append(f"| {key} | {metrics[key]} |")
    lines += [f"| {key} | {value} |" for key, value in metrics.items() if key.startswith("rms_error_")]
    lines += ["", "### What was done", "", "| t [s] | event |", "|---|---|"]
    lines += [f"| {event.time:.3f} | {event.what} |" for event in session.events]
    return "\n".join(lines) + "\n"

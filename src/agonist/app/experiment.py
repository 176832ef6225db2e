"""What an experiment is, what its run leaves, and how an experiment module registers one; the
lookup by name is :mod:`agonist.app.registry`, which imports every experiment module
(this one imports none of them, so they import it without an import circle)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Callable, Optional

from agonist.app.config import dotted, merge, packaged
from agonist.app.config.schema import validate
from agonist.errors import ConfigError


@dataclass
class RunResult:
    """What a run leaves: its metrics, a report in Markdown and the files it wrote; ``error``
    names what ended it early (a robot's error), None when nothing did."""

    metrics: dict
    report: str
    files: list = field(default_factory=list)
    error: Optional[str] = None

    @property
    def interrupted(self) -> bool:
        """True when any run of it was cut short (Ctrl-C): its report is partial."""
        return any(isinstance(m, dict) and m.get("interrupted") for m in self.metrics.values())


@dataclass(frozen=True)
class Experiment:
    """An experiment: ``run(config, out_dir, progress, **options) -> RunResult`` (options are the
    command line's sweep settings: workers, backend, address, quick); a sweepable one also has
    ``point(config) -> dict``, one run's flat metrics (numbers, strings, bools) and nothing
    written, which the sweep engine calls for each point of a grid; one that can refuse a
    configuration before it runs has ``check(config)``, which ``agonist check`` calls too (a
    ConfigError with the reason)."""

    name: str
    description: str
    run: Callable[..., RunResult]
    config_name: str
    point: Optional[Callable[[dict], dict]] = None
    videos: bool = False  # its run takes video=True (--video) and writes an MP4 per run
    check: Optional[Callable[[dict], None]] = None

    def defaults(self) -> dict:
        return packaged(self.config_name)

    def resolve(self, overrides: Optional[dict] = None, source: str = "command line") -> dict:
        """The packaged configuration with dotted overrides applied and checked against the
        schema (:mod:`agonist.app.config.schema`)."""
        return configuration(self.config_name, dotted(overrides or {}), source)

    def configuration(self, tables: Mapping, source: str) -> dict:
        """The packaged configuration with ``tables`` (nested, as in a TOML file) applied and
        checked against the schema."""
        return configuration(self.config_name, tables, source)

    def sweep_point(self) -> SweepPoint:
        """This experiment's point function for the sweep engine (a ConfigError naming the
        sweepable experiments if it has none)."""
        if self.point is None:
            sweepable = sorted(name for name, known in _EXPERIMENTS.items() if known.point is not None)
            raise ConfigError(f"experiment '{self.name}' is not sweepable (it has no point function); "
                              f"sweepable experiments: {', '.join(sweepable)}")
        return SweepPoint(self.name, self.config_name, self.point)


@dataclass(frozen=True)
class SweepPoint:
    """A sweepable experiment as the sweep engine's point function: ``point(overrides)`` resolves
    the dotted ``overrides`` against the packaged configuration ``config_name`` and returns
    ``metrics(config)``. It pickles as the names of its parts, so a worker process (local or on
    Ray) imports only the module of ``metrics``, which must be a module-level function."""

    name: str
    config_name: str
    metrics: Callable[[dict], dict]

    def __call__(self, overrides: dict) -> dict:
        return self.metrics(configuration(self.config_name, dotted(overrides), "sweep point"))

    def check(self, overrides: dict, source: str) -> None:
        """A ConfigError naming ``source`` and the field if ``overrides`` do not resolve."""
        configuration(self.config_name, dotted(overrides), source)

    def sweep(self, points: list, out_dir, **options):
        """:func:`agonist.app.sweep.run_sweep` of this point function over ``points`` (a list of
        override dicts), every point checked first; ``options`` are run_sweep's (workers,
        backend, address, progress)."""
        from agonist.app.sweep import run_sweep

        return run_sweep(self, points, out_dir, name=self.name, check=self.check, **options)


_EXPERIMENTS: dict = {}


def register(name: str, description: str, config_name: Optional[str] = None, point=None, videos: bool = False,
             check=None):
    """Decorator registering ``run`` under ``name`` with the packaged ``<config_name>.toml``
    (and, for a sweepable experiment, its ``point`` function; ``videos`` for one whose run
    takes ``video=True``; ``check`` for one that refuses some configurations before running)."""

    def decorate(run):
        _EXPERIMENTS[name] = Experiment(name, description, run, config_name or name, point, videos, check)
        return run

    return decorate


def registered() -> dict:
    """The experiments registered so far, by name (every one once the registry is imported)."""
    return dict(_EXPERIMENTS)


def configuration(config_name: str, tables: Mapping, source: str) -> dict:
    """The packaged configuration ``<config_name>.toml`` with ``tables`` (nested overrides)
    applied and checked against the schema; ``source`` names where the overrides came from."""
    defaults = packaged(config_name)
    return validate(merge(defaults, tables, source), defaults, source, config_name)


def merge_overrides(config: dict, overrides: dict, source: str = "command line",
                    experiment: Optional[Experiment] = None) -> dict:
    """``config`` with dotted overrides applied and checked against it and the schema (with the
    ranges specific to ``experiment``'s configuration when it is given)."""
    merged = merge(config, dotted(overrides), source)
    return validate(merged, config, source, experiment.config_name if experiment else None)

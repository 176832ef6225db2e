"""The experiments the CLI and the sweeps know, by name: each a packaged TOML configuration and
the code that runs it, measures it and draws it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

from agonist._core import ConfigError
from agonist.experiments.config import dotted, merge, packaged, read_toml
from agonist.experiments.schema import validate


@dataclass
class RunResult:
    """What a run leaves: its metrics, a report in Markdown and the files it wrote."""

    metrics: dict
    report: str
    files: list = field(default_factory=list)


@dataclass(frozen=True)
class Experiment:
    """An experiment: ``run(config, out_dir, progress, **options) -> RunResult`` (options are the
    command line's sweep settings: workers, backend, address, quick); a sweepable one also has
    ``point(config) -> dict``, one run's flat metrics (numbers, strings, bools) and nothing
    written, which the sweep engine calls for each point of a grid."""

    name: str
    description: str
    run: Callable[..., RunResult]
    config_name: str
    point: Optional[Callable[[dict], dict]] = None

    def defaults(self) -> dict:
        return packaged(self.config_name)


_EXPERIMENTS: dict = {}


def register(name: str, description: str, config_name: Optional[str] = None, point=None):
    """Decorator registering ``run`` under ``name`` with the packaged ``<config_name>.toml``
    (and, for a sweepable experiment, its ``point`` function)."""

    def decorate(run):
        _EXPERIMENTS[name] = Experiment(name, description, run, config_name or name, point)
        return run

    return decorate


def experiments() -> dict:
    """Every registered experiment, by name (importing the modules that register them)."""
    from agonist.experiments import catalogue  # noqa: F401  (registers on import)

    return dict(_EXPERIMENTS)


def get(name: str) -> Experiment:
    known = experiments()
    if name not in known:
        raise ConfigError(f"unknown experiment '{name}'; experiments: {', '.join(sorted(known))}")
    return known[name]


def resolve(name: str, overrides: Optional[dict] = None, source: str = "command line") -> dict:
    """The packaged configuration of ``name`` with dotted overrides applied and checked against
    the schema (:mod:`agonist.experiments.schema`)."""
    experiment = get(name)
    return checked(experiment, merge(experiment.defaults(), dotted(overrides or {}), source), source)


def load(path) -> tuple:
    """A user's TOML file: its ``experiment`` field names the experiment, the rest overrides
    that experiment's packaged configuration. Returns (experiment, config), checked."""
    content = read_toml(path)
    name = content.pop("experiment", None)
    if not isinstance(name, str):
        raise ConfigError(f"{path}: needs a top-level field experiment = \"NAME\" "
                          f"(one of {', '.join(sorted(experiments()))})")
    experiment = get(name)
    return experiment, checked(experiment, merge(experiment.defaults(), content, str(path)), str(path))


def merge_overrides(config: dict, overrides: dict, source: str = "command line",
                    experiment: Optional[Experiment] = None) -> dict:
    """``config`` with dotted overrides applied and checked against it and the schema (with the
    ranges specific to ``experiment``'s configuration when it is given)."""
    merged = merge(config, dotted(overrides), source)
    return validate(merged, config, source, experiment.config_name if experiment else None)


def checked(experiment: Experiment, config: dict, source: str) -> dict:
    """``config`` (a merged configuration of ``experiment``) if the schema accepts every field."""
    return validate(config, experiment.defaults(), source, experiment.config_name)

"""The experiments the CLI and the sweeps know, by name: each a packaged TOML configuration and
the code that runs it, measures it and draws it. Importing this module imports every experiment
module (:mod:`agonist.app.studies`), each of which registers itself."""

from __future__ import annotations

from typing import Optional

from agonist.app import studies  # noqa: F401  (registers every experiment)
from agonist.app.config import read_toml
from agonist.app.experiment import Experiment, RunResult, SweepPoint, merge_overrides, registered
from agonist.errors import ConfigError

__all__ = ["Experiment", "RunResult", "SweepPoint", "experiments", "get", "load", "merge_overrides", "resolve",
           "sweep_point"]

def experiments() -> dict:
    """Every experiment, by name."""
    return registered()


def get(name: str) -> Experiment:
    known = experiments()
    if name not in known:
        raise ConfigError(f"unknown experiment '{name}'; experiments: {', '.join(sorted(known))}")
    return known[name]


def resolve(name: str, overrides: Optional[dict] = None, source: str = "command line") -> dict:
    """The packaged configuration of ``name`` with dotted overrides applied and checked against
    the schema (:mod:`agonist.app.config.schema`)."""
    return get(name).resolve(overrides, source)


def sweep_point(name: str) -> SweepPoint:
    """The point function of the sweepable experiment ``name``, for :func:`agonist.app.sweep.run_sweep`."""
    return get(name).sweep_point()


def load(path) -> tuple:
    """A user's TOML file: its ``experiment`` field names the experiment, the rest overrides
    that experiment's packaged configuration. Returns (experiment, config), checked."""
    content = read_toml(path)
    name = content.pop("experiment", None)
    if not isinstance(name, str):
        raise ConfigError(f"{path}: needs a top-level field experiment = \"NAME\" "
                          f"(one of {', '.join(sorted(experiments()))})")
    experiment = get(name)
    return experiment, experiment.configuration(content, str(path))

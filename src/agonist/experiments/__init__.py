"""The reproduction app's experiments: each experiment of the papers (and the new ones) as a
packaged TOML configuration plus the code that runs, measures and draws it, registered by name
(:mod:`agonist.experiments.registry`). It needs ``pip install "agonist[experiments]"``."""

from agonist.experiments.experiment import register
from agonist.experiments.registry import Experiment, RunResult, SweepPoint, experiments, get, load, resolve

__all__ = ["Experiment", "RunResult", "SweepPoint", "experiments", "get", "load", "register", "resolve"]

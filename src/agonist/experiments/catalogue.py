"""Imports every experiment module, so that each registers itself."""

from agonist.experiments import faults, hardware, model_error, paper000, paper001, paper002  # noqa: F401

"""Imports every experiment module, so that each registers itself."""

from agonist.experiments import (  # noqa: F401
    any_arm,
    faults,
    figure8_franka,
    hardware,
    model_error,
    paper000,
    paper001,
    paper002,
    singularity,
)

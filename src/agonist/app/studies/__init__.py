"""The studies, one module per experiment (or family of experiments): importing this package
imports each, and each registers its experiments (:func:`agonist.app.experiment.register`)."""

from agonist.app.studies import (  # noqa: F401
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

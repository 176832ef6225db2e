"""The studies, one module per experiment (or family of experiments): importing this package
imports every module in it, and each registers its experiments
(:func:`agonist.app.experiment.register`). A new study is a new module here."""

import importlib
import pkgutil

for _study in sorted(info.name for info in pkgutil.iter_modules(__path__)):
    importlib.import_module(f"{__name__}.{_study}")

"""The import paths before 0.2, when the reproduction app moved into :mod:`agonist.app`, the arm's
modules into :mod:`agonist.arm`, the sizing into :mod:`agonist.design`, and
``agonist.control.composition`` took the plural of the C++ ``arm/compositions.hpp`` it wraps:
they keep working for one minor version, each with a DeprecationWarning naming the new path, and
go in 0.3. ``import agonist`` installs the finder; it imports nothing until an old path is
imported."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

_STUDIES = ("any_arm", "faults", "figure8_franka", "hardware", "model_error", "paper001", "paper002", "singularity")
_REPORTS = ("docs_pages", "figures", "html_report", "markdown_html")
_ANALYSIS = ("energy", "limiter_events", "metrics", "phases", "statistics")

#: Old module -> the modules its names now live in (the first that has a name gives it).
MOVED = {
    "agonist.cli": ("agonist.app.cli",),
    "agonist.demo": ("agonist.app.demo",),
    "agonist.sweep": ("agonist.app.sweep",),
    "agonist.runs": ("agonist.app.runs",),
    "agonist.progress": ("agonist.app.progress",),
    "agonist.outputs": ("agonist.app.outputs",),
    "agonist.video": ("agonist.app.reports.video",),
    "agonist.analysis": ("agonist.app.analysis",),
    **{f"agonist.analysis.{name}": (f"agonist.app.analysis.{name}",) for name in _ANALYSIS},
    "agonist.experiments": ("agonist.app",),
    "agonist.experiments.experiment": ("agonist.app.experiment",),
    "agonist.experiments.registry": ("agonist.app.registry",),
    "agonist.experiments.catalogue": ("agonist.app.studies",),
    "agonist.experiments.config": ("agonist.app.config",),
    "agonist.experiments.schema": ("agonist.app.config.schema",),
    "agonist.experiments.folders": ("agonist.app.folders",),
    "agonist.experiments.plant_law": ("agonist.app.harness.plant_law",),
    "agonist.experiments.baselines": ("agonist.app.harness.baselines",),
    "agonist.experiments.paper000": ("agonist.app.studies.paper000", "agonist.app.harness.arm_on_path"),
    **{f"agonist.experiments.{name}": (f"agonist.app.studies.{name}",) for name in _STUDIES},
    **{f"agonist.experiments.{name}": (f"agonist.app.reports.{name}",) for name in _REPORTS},
    "agonist.robot": ("agonist.arm.robot",),
    "agonist.description": ("agonist.arm.description",),
    "agonist.control.sampled_data": ("agonist.design.sampled_data",),
    "agonist.control.gain_design": ("agonist.design.gain_design",),
    "agonist.control.composition": ("agonist.control.compositions",),
}
#: The old packages (their submodules are imported through this finder too).
PACKAGES = ("agonist.analysis", "agonist.experiments")


class _MovedModule(types.ModuleType):
    """An old path: every name read from it comes from where it lives now."""

    _targets: tuple = ()

    def __getattr__(self, name: str):
        for target in self._targets:
            module = importlib.import_module(target)
            if hasattr(module, name):
                return getattr(module, name)
        old = f"{self.__name__}.{name}"
        if old in MOVED:  # a submodule of an old package, read as an attribute
            return importlib.import_module(old)
        raise AttributeError(f"module {self.__name__!r} (now {', '.join(self._targets)}) has no attribute {name!r}")


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, name, path=None, target=None):
        if name not in MOVED:
            return None
        return importlib.util.spec_from_loader(name, self, is_package=name in PACKAGES)

    def create_module(self, spec):
        targets = MOVED[spec.name]
        warnings.warn(f"{spec.name} moved to {' and '.join(targets)}; the old path goes in agonist 0.3",
                      DeprecationWarning, stacklevel=3)
        module = _MovedModule(spec.name)
        module._targets = targets
        return module

    def exec_module(self, module) -> None:
        if module.__name__ in PACKAGES:
            module.__path__ = []


def install() -> None:
    """Puts the finder last on ``sys.meta_path`` (once): only a name no module has any more reaches it."""
    if not any(isinstance(finder, _Finder) for finder in sys.meta_path):
        sys.meta_path.append(_Finder())

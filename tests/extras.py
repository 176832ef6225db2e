"""Optional parts a test needs (an extra's package): imported, or the test skipped where the
extra is not installed. Under CI (``CI`` set) every extra is installed, so a missing one fails
the test instead of skipping it: a skip there would hide a broken module."""

import importlib
import os
from pathlib import Path

import pytest

from agonist.arm import models


def needed(module: str):
    """``module`` imported; outside CI a pytest skip naming the extra when it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"{module} is not installed (its extra: see pyproject.toml)")


def arm_file(name: str) -> Path:
    """The model file of the arm ``name`` (agonist.arm.models.resolve: a packaged model or an extra's
    arm); outside CI a skip when its extra is not installed."""
    try:
        return Path(models.resolve(name))
    except ValueError:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"the arm {name!r} is not installed (its extra: see pyproject.toml)")


def unavailable(reason: str):
    """A part of the machine a test needs is missing: outside CI a skip with ``reason``; under CI,
    where .ci/run installs every part, a failure."""
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI installs it: see .ci/run)")
    pytest.skip(reason)

"""MJCF models of KUKA arms shipped with agonist.

Each model is a mesh-free MuJoCo MJCF file written for this project from published
parameters; the header comment of each file cites the source of every number. All models
have hinge joints ``joint1``..``joint7``, bodies ``link1``..``link7``, torque actuators named
after the joints (ctrlrange = the arm's joint torque limits in N m) and the sites ``elbow``
(origin of link 4) and ``flange`` (tool flange of link 7). Pinocchio's
``buildModelFromMJCF`` turns the bodies and sites into frames of the same names.

This module imports nothing from the rest of the package.
"""

from pathlib import Path

__all__ = ["names", "path"]

_DIRECTORY = Path(__file__).resolve().parent
_NAMES = ("kuka_lwr4", "kuka_iiwa7", "kuka_iiwa14")
#: The benches of papers 001 and 002 (not arms: no elbow or flange sites, unlimited motors).
_BENCHES = ("rotary_bench", "planar_3link")


def names() -> list[str]:
    """Return the names of the packaged arm models, e.g. ``["kuka_lwr4", ...]``."""
    return list(_NAMES)


def path(name: str) -> str:
    """Return the absolute path of the MJCF file of the packaged model ``name``.

    Args:
        name: one of :func:`names` (``"kuka_lwr4"``, ``"kuka_iiwa7"``, ``"kuka_iiwa14"``) or
            a bench of papers 001 and 002 (``"rotary_bench"``, ``"planar_3link"``).

    Raises:
        ValueError: if ``name`` is not a packaged model; the message lists the available ones.
    """
    if name not in _NAMES + _BENCHES:
        raise ValueError(
            f"unknown model {name!r}; available models: {', '.join(_NAMES + _BENCHES)}"
        )
    return str(_DIRECTORY / f"{name}.xml")

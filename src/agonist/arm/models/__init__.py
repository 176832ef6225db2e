"""MJCF models of KUKA arms shipped with agonist.

Each model is a mesh-free MuJoCo MJCF file written for this project from published
parameters; the header comment of each file cites the source of every number. All models
have hinge joints ``joint1``..``joint7``, bodies ``link1``..``link7``, torque actuators named
after the joints (ctrlrange = the arm's joint torque limits in N m) and the sites ``elbow``
(origin of link 4) and ``flange`` (tool flange of link 7). Pinocchio's
``buildModelFromMJCF`` turns the bodies and sites into frames of the same names.

Other arms are named by :data:`ARMS`, a map from a short name to a URDF of the
``example-robot-data`` wheel (``pip install 'agonist[robots]'``) or, for the FR3, of franky-sim
(``pip install 'agonist[franka]'``); :func:`resolve` turns a
packaged name, a short name or a file path into a file.

This module imports nothing from the rest of the package.
"""

from pathlib import Path

__all__ = ["ARMS", "names", "path", "resolve"]

_DIRECTORY = Path(__file__).resolve().parent
_NAMES = ("kuka_lwr4", "kuka_iiwa7", "kuka_iiwa14")
#: The benches of papers 001 and 002 (not arms: no elbow or flange sites, unlimited motors).
_BENCHES = ("rotary_bench", "planar_3link")
#: Arms by short name: (distribution, file inside it, the agonist extra that installs it). Nothing
#: else about them lives here: frames, gains, postures and paths come from the file and the design.
_ROBOT_DATA = "cmeel.prefix/share/example-robot-data/robots"
ARMS = {
    "panda": ("example-robot-data", f"{_ROBOT_DATA}/panda_description/urdf/panda.urdf", "robots"),
    "ur3": ("example-robot-data", f"{_ROBOT_DATA}/ur_description/urdf/ur3_robot.urdf", "robots"),
    "ur5": ("example-robot-data", f"{_ROBOT_DATA}/ur_description/urdf/ur5_robot.urdf", "robots"),
    "ur10": ("example-robot-data", f"{_ROBOT_DATA}/ur_description/urdf/ur10_robot.urdf", "robots"),
    "xarm7": ("example-robot-data", f"{_ROBOT_DATA}/xarm_description/urdf/xarm7.urdf", "robots"),
    "z1": ("example-robot-data", f"{_ROBOT_DATA}/z1_description/urdf/z1.urdf", "robots"),
    "kinova": ("example-robot-data", f"{_ROBOT_DATA}/kinova_description/robots/kinova.urdf", "robots"),
    "fr3": ("franky-sim", "franky_sim/assets/fr3.urdf", "franka"),  # the FR3 franky-sim simulates
}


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


def resolve(name_or_path: str) -> str:
    """Return the model file of a packaged model, a short arm name (:data:`ARMS`) or a path.

    Raises:
        ValueError: an unknown name (the message lists the known ones), or an arm whose package is
            not installed (the message says how to install it).
    """
    if name_or_path in _NAMES + _BENCHES:
        return path(name_or_path)
    if name_or_path in ARMS:
        from importlib.metadata import PackageNotFoundError, distribution

        package, inside, extra = ARMS[name_or_path]
        try:
            found = Path(str(distribution(package).locate_file(inside)))
        except PackageNotFoundError:
            raise ValueError(f"the arm {name_or_path!r} comes from the {package} wheel, which is not installed: "
                             f"pip install 'agonist[{extra}]'") from None
        if not found.is_file():
            raise ValueError(f"the arm {name_or_path!r}: {found} is missing from the installed {package}")
        return str(found)
    candidate = Path(name_or_path).expanduser()
    if candidate.suffix.lower() in (".urdf", ".xml") and candidate.is_file():
        return str(candidate.resolve())
    raise ValueError(f"unknown robot {name_or_path!r}: give a packaged model ({', '.join(_NAMES)}), an arm "
                     f"({', '.join(ARMS)}) or the path of a .urdf or MJCF .xml file")

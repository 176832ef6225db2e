"""agonist's C++ core, model layer and control tree."""

from collections.abc import Sequence
import enum
from typing import Annotated, overload

import numpy
from numpy.typing import NDArray


__version__: str
PINOCCHIO_VERSION: str

class AgonistError(Exception):
    """The base of every error agonist raises."""

class ConfigError(AgonistError, ValueError):
    """
    An invalid parameter or configuration (a ValueError), raised where it is given; the message names the owner, the field and the value.
    """

class Profile:
    """
    A per-axis force profile F(e) with its energy E(e); see Sigmoid and Linear.
    """

    @overload
    def force(self, error: float) -> float:
        """F(e) [N or N m] for an error e [m or rad]."""

    @overload
    def force(self, error: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)]) -> NDArray[numpy.float64]:
        """F(e) elementwise for a NumPy array of errors."""

    @overload
    def energy(self, error: float) -> float:
        """E(e) [J], the integral of F from 0 to e (paper 000 eq. 7)."""

    @overload
    def energy(self, error: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)]) -> NDArray[numpy.float64]:
        """E(e) elementwise for a NumPy array of errors."""

    @property
    def kind(self) -> str:
        """'sigmoid', 'linear' or 'bands'."""

    @property
    def stiffness(self) -> float:
        """K_0 [N/m or N m/rad]."""

    @property
    def linear_limit(self) -> float:
        """x~_0 [m or rad] (inf when linear; the smaller side's for bands)."""

    @property
    def saturation(self) -> float:
        """
        x~_b [m or rad] (inf when linear; the larger last breakpoint for bands).
        """

    @property
    def max_force(self) -> float:
        """F_max [N or N m] (inf when linear; sup |F| for bands)."""

    @property
    def shape(self) -> float:
        """S [-]."""

    @property
    def peak_force(self) -> float:
        """
        sup |F| = max(F_max, K_0 x_0); for bands the largest level or K_0 x~_0 of both sides.
        """

    @property
    def max_slope(self) -> float:
        """
        The largest slope dF/de, max(K_0, S dF/(x_b - x_0)) (k_max of docs/theory.md); max(K_0, max_j dF_j/b_j) for bands.
        """

    def slope_range(self, magnitude: float) -> tuple:
        """
        (lowest, highest) slope dF/de [N/m or N m/rad] over |e| <= magnitude [m or rad], magnitude >= 0.
        """

    @property
    def bands(self) -> list[Band]:
        """The positive side's bands (e > 0); empty unless kind is 'bands'."""

    @property
    def negative_bands(self) -> list[Band]:
        """
        The negative side's bands (e < 0, as magnitudes); empty unless kind is 'bands'.
        """

    @property
    def side_linear_limits(self) -> tuple:
        """
        (x~_0 of e > 0, x~_0 of e < 0) [m or rad]; both linear_limit unless kind is 'bands'.
        """

    def __repr__(self) -> str: ...

class Sigmoid(Profile):
    """
    The sigmoidal profile of paper 000 eq. 6. Units: stiffness K_0 [N/m or N m/rad], linear_limit x~_0 and saturation x~_b [m or rad], max_force F_max [N or N m], shape S [-].
    """

    def __init__(self, stiffness: float, linear_limit: float, saturation: float, max_force: float, shape: float = 20.0) -> None: ...

    @staticmethod
    def _sized(stiffness: float, linear_limit: float, saturation: float, max_force: float, shape: float = 20.0) -> Sigmoid:
        """
        The same profile without the warning: for the sizing's own profiles (agonist.design), which may peak above max_force by design.
        """

class Linear(Profile):
    """The linear profile F = K_0 e (no saturation)."""

    def __init__(self, stiffness: float) -> None: ...

class Band:
    """
    One band of a Bands profile: the force holds the previous level up to rise_start [m or rad], then rises to level [N or N m] by end [m or rad].
    """

    def __init__(self, rise_start: float, end: float, level: float) -> None: ...

    @property
    def rise_start(self) -> float:
        """r_j [m or rad]."""

    @property
    def end(self) -> float:
        """x_j [m or rad], the band's breakpoint."""

    @property
    def level(self) -> float:
        """F_j [N or N m]."""

    def __repr__(self) -> str: ...

class Bands(Profile):
    """
    A multi-band profile (docs/theory.md, 'Multi-band profiles'): K_0 e up to linear_limit x~_0 [m or rad], then up to 16 bands, each rising in its last part (the sigmoid's branch with shape S [-]) to its level [N or N m]; F_n beyond the last breakpoint. stiffness K_0 [N/m or N m/rad]. The negative side (e < 0) has the same bands unless negative_linear_limit and negative_bands are given.
    """

    def __init__(self, *, stiffness: float, linear_limit: float, bands: Sequence[Band], shape: float = 20.0, negative_linear_limit: float | None = None, negative_bands: Sequence[Band] | None = None) -> None: ...

class ConvergenceRule(enum.Enum):
    """How an FIC axis converges once its error shrinks."""

    original = 0
    """
    Paper 000: K_c = 4 E(x_max) / x_max^2, force clamped to F_max (jumps at the turn).
    """

    antagonist = 1
    """
    Paper 001: the virtual antagonist, K_c = 2 F(x_max) / x_max, no force jump.
    """

    continuous = 2
    """
    Continuous at every switch: the force moves with the error between the profile and a
    braking line, slope L F(x_max)/x_max inwards (L = 1 + sqrt 2) and that plus the
    profile's steepest slope outwards (docs/theory.md, 'The continuous rule').
    """

class RestPhase(enum.Enum):
    """The phase of an axis at rest (|de/dt| < v_rest)."""

    diverging = 0
    """Rest is a plain spring on the profile (the papers)."""

    unchanged = 1
    """Rest keeps the last phase: a hysteresis (the sampled-data law)."""

class FicOptions:
    """
    The options of one FIC axis (see FractalImpedance for each field's meaning and units).
    """

    def __init__(self, rule: object = ConvergenceRule.antagonist, rest_band: float = 0.0, rest_phase: object = RestPhase.diverging, damping: float = 0.0, hold_period: float = 0.0, delay_ticks: float = 0.0, restart_time: float = 0.05, restart_rate: float = 0.0) -> None: ...

    @property
    def rule(self) -> ConvergenceRule: ...

    @property
    def rest_band(self) -> float:
        """v_rest [m/s or rad/s]."""

    @property
    def rest_phase(self) -> RestPhase: ...

    @property
    def damping(self) -> float:
        """D [N s/m or N m s/rad]."""

    @property
    def hold_period(self) -> float:
        """T [s] of the hold average (0: off)."""

    @property
    def delay_ticks(self) -> float:
        """d [ticks] of measurement delay the hold predicts over."""

    @property
    def restart_time(self) -> float:
        """
        Continuous rule: the time [s] at rest off the profile before a restart (needs hold_period).
        """

    @property
    def restart_rate(self) -> float:
        """
        Continuous rule: the rate [N/s or N m/s] of a restart back onto the profile (0: never).
        """

    def __repr__(self) -> str: ...

class FractalImpedance:
    """
    N independent fractal impedance axes (paper 000 Alg. 1, paper 001 Alg. 1).

    rule: 'antagonist' (paper 001, no force jump at the entry), 'original' (paper 000), or
    'continuous' (no force step at any switch; docs/theory.md).
    rest_band v_rest [m/s or rad/s]: |de/dt| < v_rest is at rest, a scalar or one per axis.
    rest_phase: 'diverging' (rest is a plain spring, the papers) or 'unchanged' (rest keeps
    the phase: a hysteresis of the phase test, the sampled-data law).
    damping D [N s/m or N m s/rad]: passive -D v on the measured velocity, a scalar or one
    per axis.
    hold_period T [s] > 0 enables the hold-averaged force (docs/theory.md), with
    delay_ticks d, the ticks the measurement is late (the hold averages over the
    predicted true error path [e - d T v, e - d T v + T de]).
    An axis converges only while its error lies between 0 and x_max, so
    |h| <= peak_force + D |v| on any input. The public implementation of paper 000 is
    rule='original', rest_band=1e-2, error_rate = -measured velocity.
    """

    @overload
    def __init__(self, profiles: Sequence[Profile], rule: object = ConvergenceRule.antagonist, rest_band: object = 0.0, rest_phase: object = RestPhase.diverging, damping: object = 0.0, hold_period: float = 0.0, delay_ticks: float = 0.0) -> None: ...

    @overload
    def __init__(self, profiles: Sequence[Profile], options: Sequence[FicOptions]) -> None:
        """One profile and one FicOptions per axis."""

    @staticmethod
    def pose(translation: Profile, rotation: Profile, rule: object = ConvergenceRule.antagonist, rest_band: object = 0.0, rest_phase: object = RestPhase.diverging, damping: object = 0.0, hold_period: float = 0.0, delay_ticks: float = 0.0) -> FractalImpedance:
        """
        Six axes [x, y, z, rx, ry, rz]: the translation profile thrice, then the rotation one.
        """

    @staticmethod
    def position(profile: Profile, rule: object = ConvergenceRule.antagonist, rest_band: object = 0.0, rest_phase: object = RestPhase.diverging, damping: object = 0.0, hold_period: float = 0.0, delay_ticks: float = 0.0) -> FractalImpedance:
        """Three translation axes [x, y, z]."""

    @overload
    def update(self, error: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], error_rate: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], velocity: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        One tick: error e = x_d - x, its rate de/dt and the measured velocity v (default
        -de/dt, a still target). Returns the force h [N or N m]; always finite (a non-finite
        input gives 0 on its axis and latches `fault`).
        """

    @overload
    def update(self, error: object, error_rate: object, velocity: object | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The same for sequences or scalars (converted with numpy.asarray)."""

    def retune(self, axis: int, profile: Profile) -> None:
        """Replaces one axis's profile; its phase and x_max are kept."""

    def configure(self, axis: int, rule: object | None = None, rest_band: float | None = None, rest_phase: object | None = None, damping: float | None = None, hold_period: float | None = None, delay_ticks: float | None = None, restart_time: float | None = None, restart_rate: float | None = None) -> None:
        """
        Changes one axis's options between ticks (None keeps an option); its phase and x_max
        are kept. Invalid values raise ConfigError and change nothing.
        """

    def options(self, axis: int) -> FicOptions:
        """One axis's FicOptions."""

    def reset(self) -> None:
        """Forgets every axis's phase and x_max, and clears the fault."""

    def clear_fault(self) -> None: ...

    @property
    def fault(self) -> bool:
        """True once any update had a non-finite input (latched)."""

    @property
    def force(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The force returned by the last update."""

    @property
    def peak_error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        x_max per axis [m or rad]: the error at the end of the last divergence.
        """

    @property
    def diverging(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(None,), order='C')]:
        """The phase of each axis at the last update."""

    @property
    def convergence_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """K_c per axis (0 while diverging)."""

    @property
    def stored_energy(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        The storage function per axis [J] at the last update (docs/theory.md, Energy).
        """

    @property
    def profiles(self) -> list[Profile]: ...

    @property
    def rule(self) -> str: ...

    @property
    def rest_band(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """v_rest per axis [m/s or rad/s]."""

    @property
    def rest_phase(self) -> str: ...

    @property
    def damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """D per axis [N s/m or N m s/rad]."""

    @property
    def hold_period(self) -> float: ...

    @property
    def delay_ticks(self) -> float: ...

    def __len__(self) -> int: ...

    def __repr__(self) -> str: ...

def loop_gain(slope: float, period: float, mass: float) -> float:
    """
    a = k T^2 / m [-]: the discrete loop gain of a slope k [N/m or N m/rad] on an effective mass
    m [kg or kg m^2] under a zero-order hold of period T [s] (docs/theory.md).
    """

def max_convergence_stiffness(profile: Profile, rule: object = ConvergenceRule.antagonist) -> float:
    """
    The largest convergence stiffness K_c(x_max) over every x_max [N/m or N m/rad].
    """

def max_axis_slope(profile: Profile, rule: object = ConvergenceRule.antagonist) -> float:
    """
    The steepest slope an FIC axis presents: its profile's or its convergence spring's.
    """

def linear_region_slope(stiffness: float, rule: object = ConvergenceRule.antagonist) -> float:
    """
    The slope a rule presents in the linear region [N/m or N m/rad] for K_0 = stiffness: 2 K_0
    (the papers' convergence spring) or (L + 1) K_0 (the continuous rule's reload). Widening the
    band cannot lower it.
    """

CONTINUOUS_DESCENT_RATIO: float = 2.414213562373095

class Widening:
    """The outcome of widen_for_sampling."""

    @property
    def profile(self) -> Profile:
        """The widened profile (K_0, x_0, F_max, S unchanged)."""

    @property
    def feasible(self) -> bool:
        """False when the linear region's slope already breaks the bound."""

    @property
    def gain_before(self) -> float:
        """a of the steepest slope before [-]."""

    @property
    def gain_after(self) -> float:
        """a of the steepest slope after [-]."""

def widen_for_sampling(profile: Profile, rule: object, period: float, mass: float, max_gain: float) -> Widening:
    """
    Widens the sigmoid band until every slope the axis presents meets k T^2 / m <= max_gain
    (period T [s], effective mass m [kg or kg m^2]); K_0, x_0, F_max and S are kept.
    Returns a Widening; `feasible` is False when the linear region's slope (linear_region_slope)
    breaks the bound.
    """

class LinearImpedance:
    """
    h = K e - B v (paper 002 eqs. 9-10; in joint space eq. 14). stiffness K
    [N/m or N m/rad] and damping B [N s/m or N m s/rad]: a 1-D array (the
    diagonal) or a symmetric positive semidefinite matrix.
    """

    def __init__(self, stiffness: object, damping: object) -> None: ...

    @overload
    def update(self, error: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], velocity: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        One tick: error e = x_d - x and measured velocity v; returns h = K e - B v.
        """

    @overload
    def update(self, error: object, velocity: object) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The same for sequences or scalars."""

    def retune(self, stiffness: object, damping: object) -> None:
        """
        Replaces K and B between ticks (1-D diagonals or matrices, checked as at construction).
        """

    def reset(self) -> None: ...

    def clear_fault(self) -> None: ...

    @property
    def fault(self) -> bool: ...

    @property
    def stored_energy(self) -> float:
        """e^T K e / 2 [J] at the last update."""

    @property
    def stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @property
    def damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    def __len__(self) -> int: ...

class NullspaceProjector:
    """
    The projector N = I - J^T (J#)^T, J# = W^-1 J^T (J W^-1 J^T)^-1 (paper 002
    eqs. 3, 5, 15, 16) of a primary task with `rows` rows on `joints` joints.
    W = I until set_weighting(W) (constant) or update(J, W) (per tick, e.g. M(q));
    set_no_weighting() means W^-1 = 0, N = I. Near singular J W^-1 J^T the inverse
    is damped and never NaN: below sigma_min < singular_threshold sigma_max the
    damping is lambda^2 = (1 - (sigma_min/(epsilon sigma_max))^2) max_damping sigma_max.
    """

    def __init__(self, rows: int, joints: int, singular_threshold: float = 1e-06, max_damping: float = 1e-06) -> None: ...

    def set_weighting(self, weighting: object) -> None:
        """A constant weighting W (symmetric positive definite, joints x joints)."""

    def set_no_weighting(self) -> None:
        """W^-1 = 0: N = I (superposition)."""

    @overload
    def update(self, jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """N for J with the stored weighting."""

    @overload
    def update(self, jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], weighting: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """N for J with a per-tick weighting W (e.g. M(q))."""

    def project(self, primary: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], secondary: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """tau_1 + N tau_2 with the N of the last update."""

    def clear_fault(self) -> None: ...

    @property
    def nullspace(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @property
    def generalized_inverse_transpose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """(J#)^T of the last update (rows x joints)."""

    @property
    def conditioning(self) -> float:
        """
        The conditioning of J W^-1 J^T: sigma_max / sigma_min on the eigen path, the 1-norm
        condition number ||A||_1 ||A^-1||_1 (an upper bound of it) on the Cholesky fast path.
        """

    @property
    def conditioning_is_estimate(self) -> bool:
        """True when `conditioning` is the fast path's 1-norm bound."""

    @property
    def damping(self) -> float:
        """lambda^2 of the last update (0 when not near-singular)."""

    @property
    def fault(self) -> bool: ...

    @property
    def superposition(self) -> bool: ...

    @property
    def rows(self) -> int: ...

    @property
    def joints(self) -> int: ...

class SuccessiveProjector:
    """
    A hierarchy by successive projection: tau = tau_1 + N_1 tau_2 +
    N_12 tau_3 + ..., N_1..k the projector of [J_1; ...; J_k].
    """

    def __init__(self, level_rows: Sequence[int], joints: int, singular_threshold: float = 1e-06, max_damping: float = 1e-06) -> None: ...

    def set_weighting(self, weighting: object) -> None: ...

    def set_no_weighting(self) -> None: ...

    @overload
    def update(self, jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> None: ...

    @overload
    def update(self, jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], weighting: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> None: ...

    def torque(self, level_torques: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """level_torques: joints x levels, one column per level."""

    def nullspace(self, k: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """The projector into the nullspace of levels 1..k+1."""

    def clear_fault(self) -> None: ...

    @property
    def fault(self) -> bool: ...

    @property
    def levels(self) -> int: ...

    @property
    def joints(self) -> int: ...

class DampedNullspaceProjector:
    """
    Franka's damped pseudo-inverse projector N = I - J^T (J J^T + lambda^2 I)^-1 J of a task
    with `rows` rows on `joints` joints (lambda = `damping` > 0): symmetric, eigenvalues in
    (0, 1], ||J N|| <= lambda / 2, bounded at singular J. A non-finite J gives N = 0 and a fault.
    """

    def __init__(self, rows: int, joints: int, damping: float = 0.2) -> None: ...

    def update(self, jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """N for this J (rows x joints)."""

    def clear_fault(self) -> None: ...

    @property
    def nullspace(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @property
    def damping(self) -> float:
        """lambda."""

    @property
    def fault(self) -> bool: ...

    @property
    def rows(self) -> int: ...

    @property
    def joints(self) -> int: ...

class HapticExploration:
    """
    Force feedback by haptic exploration (paper 001 Alg. 2): adapts one
    FIC axis's reference so that the sensed force tends to desired_force F_d.
    stiffness K_0 is the FIC's [N/m or N m/rad]; contact_offset x_d is where
    contact is expected [m or rad]; sigma in (0, 1] scales the exploration step.
    """

    def __init__(self, desired_force: float, stiffness: float, contact_offset: float, sigma: float = 0.01) -> None: ...

    def update(self, position: float, previous_force: float) -> float:
        """
        One tick: the measured position x(t) and the force sensed one tick earlier F(t-1);
        returns the new reference x_d^h(t).
        """

    def set_desired_force(self, desired_force: float) -> bool: ...

    def reset(self) -> None: ...

    @property
    def reference(self) -> float: ...

    @property
    def desired_force(self) -> float: ...

    @property
    def stiffness(self) -> float: ...

    @property
    def contact_offset(self) -> float: ...

    @property
    def sigma(self) -> float: ...

    @property
    def fault(self) -> bool: ...

class OrientationError(enum.Enum):
    """How an orientation error is measured."""

    rotation_vector = 0
    """
    log(R_d R^T) as a rotation vector in the world frame, angle in [0, pi].
    """

    euler_xyz = 1
    """
    Differences of roll-pitch-yaw about the fixed axes, wrapped to (-pi, pi] (paper 000 Table 1).
    """

def wrap_angle(angle: float) -> float:
    """An angle [rad] wrapped to (-pi, pi]."""

def rotation_log(rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
    """
    The rotation vector (axis times angle in [0, pi]) of a rotation matrix.
    """

def euler_xyz(rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
    """
    Roll, pitch, yaw [rad] about the fixed axes, R = Rz(yaw) Ry(pitch) Rx(roll).
    """

def orientation_error(desired: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], measured: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], mode: object = 'rotation_vector') -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
    """
    Orientation error [rad] in the world frame: 'rotation_vector' log(R_d R^T) or
    'euler_xyz' (differences of roll-pitch-yaw, wrapped).
    """

def pose_error(desired_position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], desired_rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], mode: object = 'rotation_vector') -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
    """[p_d - p; orientation_error(R_d, R)] in [m; rad]."""

class ZoneShape(enum.Enum):
    """A zone's shape."""

    box = 0

    sphere = 1

    cylinder = 2

class Zone:
    """
    A zone in the world: shape, centre [m], rotation (zone axes in world coordinates), size [m]
    (a box's half-extents; a sphere's radius in size[0]; a cylinder's radius and half-length along
    its z in size[0], size[1]), keep_in (else keep-out) and a name.
    """

    def __init__(self, shape: ZoneShape, centre: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], size: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], keep_in: bool = False, name: str = 'zone') -> None: ...

    @property
    def shape(self) -> ZoneShape: ...

    @property
    def centre(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """[m]."""

    @property
    def rotation(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]: ...

    @property
    def size(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """[m]."""

    @property
    def keep_in(self) -> bool: ...

    @property
    def name(self) -> str: ...

    def signed_distance(self, point: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> tuple:
        """
        (signed distance [m] of a world point to the surface, negative inside; its gradient).
        """

class TargetProjection:
    """
    A target moved out of keep-out zones and into keep-in ones by a margin, a face held with
    hysteresis (docs/theory.md, "Zones").
    """

    def __init__(self, zones: Sequence[Zone], margin: float, hysteresis: float, blend: float = 0.0) -> None:
        """
        margin m [m] > 0, hysteresis [m] >= 0, blend w [m] in [0, m]: a target within w of the margin is
        moved onto a curve that meets it with a continuous velocity (0: the hard projection).
        """

    def project(self, target: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], velocity: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> tuple:
        """(the projected target [m], its velocity [m/s])."""

    @property
    def active(self) -> bool:
        """Whether the last project() moved the target."""

    @property
    def margin(self) -> float:
        """[m]."""

    @property
    def hysteresis(self) -> float:
        """[m]."""

    @property
    def blend(self) -> float:
        """w [m]."""

    @property
    def zones(self) -> list[Zone]: ...

    def reset(self) -> None:
        """Forgets the held faces."""

class Admittance:
    """
    A 3-D virtual mass-damper-spring moved by a force past a deadband with hysteresis: the
    offset hand guiding adds to a frame task's target (docs/theory.md, "Hand guiding").
    """

    def __init__(self, mass: float = 2.0, damping: float = 60.0, stiffness: float = 0.0, engage_force: float = 6.0, release_force: float = 3.0, max_speed: float = 0.25, max_offset: float = 0.5, period: float = 0.001) -> None:
        """
        mass M_a [kg], damping D_a [N s/m] (> 0 and >= K_a T / 2), stiffness K_a [N/m] (0: push and stay),
        engage_force F_on > release_force F_off [N], max_speed v_cap [m/s], max_offset r_max [m], period T [s].
        """

    def update(self, force: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """One period under the interaction force [N]; returns the offset [m]."""

    def reset(self) -> None:
        """Back to rest at a zero offset."""

    @property
    def offset(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """x [m]."""

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """v [m/s]."""

    @property
    def effective_force(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """F_eff [N] of the last update (zero while not engaged)."""

    @property
    def engaged(self) -> bool: ...

    @property
    def stored_energy(self) -> float:
        """S_a = M_a |v|^2 / 2 + K_a |x|^2 / 2 [J]."""

    @property
    def input_work(self) -> float:
        """W_a [J], the work F_eff did on it."""

    @property
    def mass(self) -> float:
        """[kg]."""

    @property
    def damping(self) -> float:
        """[N s/m]."""

    @property
    def stiffness(self) -> float:
        """[N/m]."""

    @property
    def engage_force(self) -> float:
        """[N]."""

    @property
    def release_force(self) -> float:
        """[N]."""

    @property
    def max_speed(self) -> float:
        """[m/s]."""

    @property
    def max_offset(self) -> float:
        """[m]."""

    @property
    def period(self) -> float:
        """[s]."""

class FaultReason(enum.Enum):
    """Why a tick fell back to its safe output (latched until reset)."""

    none = 0

    non_finite_input = 1

    size_mismatch = 2

    non_finite_output = 3

    law_fault = 4

    projection_fault = 5

    missing_target = 6

    missing_reading = 7

    stale_state = 8

    sustained_rate_limit = 9

    stop_requested = 10

class SafePhase(enum.Enum):
    """
    The safe mode's phase: none (healthy), hold, settle, settled, released (to the brakes).
    """

    none = 0

    hold = 1

    settle = 2

    settled = 3

    released = 4

class OutputStageCounts:
    """How many ticks each stage acted on."""

    @property
    def ticks(self) -> int: ...

    @property
    def non_finite(self) -> int:
        """Ticks with a non-finite torque or state."""

    @property
    def repeated_state(self) -> int:
        """Ticks that repeated the last sequence number."""

    @property
    def stale(self) -> int:
        """Ticks the watchdog found the state stale."""

    @property
    def saturated(self) -> int:
        """Ticks with a joint at its torque limit."""

    @property
    def rate_limited(self) -> int:
        """Ticks with a joint held to the rate limit."""

    @property
    def safe_mode(self) -> int:
        """Ticks in safe mode."""

    @property
    def stalled(self) -> int:
        """Ticks with the stalled status."""

class OutputStatus:
    """Warnings of the last tick (they latch nothing)."""

    @property
    def limiter_active(self) -> bool:
        """The saturation or the rate limiter acted."""

    @property
    def stalled(self) -> bool:
        """
        The task error stayed above stall_error with |dq| below stall_speed for stall_time.
        """

class OutputStage:
    """
    The output stage: non-finite guard, stale-state watchdog, saturation and torque
    rate limit, with a latched safe mode (docs/theory.md, "The output stage").
    """

    def __init__(self, period: float, torque_limits: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], max_torque_rate: float = 1000.0, stale_ticks: int = 0, safe_damping: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, soft_start: bool = True, stall_error: float = 0.01, stall_speed: float = 0.005, stall_time: float = 0.5, sustained_limit_time: float = 0.25, sustained_limit_share: float = 0.5, hold_time: float = 2.0, settle_time: float = 1.0, hold_stiffness: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, interface_compensates_gravity: bool = True, reckoning_time: float = 0.05) -> None: ...

    def apply(self, torque: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], velocity: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], sequence: int, hold_torque: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], upstream: FaultReason = FaultReason.none, task_error: float = float('nan'), position: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, estimated: bool = False) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        One tick: the command [N m] for the composed torque [N m], dq [rad/s], the state's sequence
        number, the safe mode's hold torque [N m] (g(q) or zeros), the controller's fault of this tick,
        the largest task error [m or rad] (NaN: none), q [rad] for the hold's spring (None: damping
        alone) and whether q and dq are an estimate the hold may use on a stale tick.
        """

    def stop(self) -> None:
        """The stop button: latches stop_requested until reset()."""

    @property
    def safe_phase(self) -> SafePhase: ...

    @property
    def stop_requested(self) -> bool: ...

    @property
    def hold_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None:
        """
        q_h [rad], the pose the safe mode holds (None while healthy or without one).
        """

    @property
    def hold_time(self) -> float:
        """[s]."""

    @property
    def settle_time(self) -> float:
        """[s]."""

    @property
    def hold_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """K_hold [N m/rad]."""

    @property
    def reckoning_time(self) -> float:
        """[s]."""

    @property
    def interface_compensates_gravity(self) -> bool: ...

    def reset(self) -> None:
        """
        Clears the fault and the watchdog; the rate limit goes on from the last command.
        """

    def restart(self) -> None:
        """reset(), a new soft start and counts from zero."""

    @property
    def fault_reason(self) -> FaultReason: ...

    @property
    def safe_mode(self) -> bool: ...

    @property
    def status(self) -> OutputStatus: ...

    @property
    def counts(self) -> OutputStageCounts: ...

    @property
    def command(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The last command [N m]."""

    @property
    def nv(self) -> int: ...

    @property
    def period(self) -> float:
        """T [s]."""

    @property
    def torque_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """[N m]."""

    @property
    def max_torque_rate(self) -> float:
        """[N m/s]."""

    @property
    def max_step(self) -> float:
        """r_max T [N m]."""

    @property
    def stale_ticks(self) -> int: ...

    @property
    def safe_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """[N m s/rad]."""

    @property
    def soft_start(self) -> bool: ...

    @property
    def stall_error(self) -> float:
        """[m or rad]."""

    @property
    def stall_speed(self) -> float:
        """[rad/s]."""

    @property
    def stall_time(self) -> float:
        """[s]."""

    @property
    def sustained_limit_time(self) -> float:
        """[s]."""

    @property
    def sustained_limit_share(self) -> float: ...

    @staticmethod
    def default_stale_ticks(period: float) -> int:
        """ceil(10 ms / T) ticks, at least 10."""

class RobotModel:
    """
    The controller's model of a fixed-base robot (Pinocchio C++), read from an MJCF or
    URDF file. update(q, dq) once per tick; then frame positions [m], rotations,
    world-aligned Jacobians [v; w] = J dq with point offsets [m] in the frame's axes,
    M(q) [kg m^2] and g(q) [N m].
    """

    @staticmethod
    def load(path: str) -> RobotModel:
        """Reads an MJCF (.xml) or URDF (.urdf) file."""

    def scaled(self, lengths: object = 1.0, masses: object = 1.0) -> RobotModel:
        """
        A copy with every link's lengths and masses scaled (a factor, or one per joint).
        """

    def copy(self) -> RobotModel:
        """An independent copy."""

    @property
    def nq(self) -> int: ...

    @property
    def nv(self) -> int: ...

    @property
    def source(self) -> str: ...

    @property
    def joint_names(self) -> list[str]: ...

    @property
    def frame_names(self) -> list[str]: ...

    def frame_id(self, name: str) -> int: ...

    def joint_index(self, name: str) -> int: ...

    def neutral(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def lower_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Joint position lower limits [rad]."""

    @property
    def upper_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Joint position upper limits [rad]."""

    @property
    def effort_limits(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The file's |tau| limits [N m]."""

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> None:
        """Sets q [rad], dq [rad/s] and computes this tick's kinematics."""

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def dq(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def updates(self) -> int: ...

    def frame_position(self, frame: int, offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ...) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """World position [m] of a point fixed on a frame."""

    def frame_rotation(self, frame: int) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]: ...

    def frame_in_joint(self, frame: int) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 4), order='F')]:
        """
        The frame's fixed placement in its joint's frame (4 x 4 homogeneous [m]).
        """

    def frame_jacobian(self, frame: int, offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ...) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """The 6 x nv world-aligned Jacobian of a point on a frame."""

    def mass_matrix(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    def gravity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    def nonlinear_effects(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    def __repr__(self) -> str: ...

def rotation_log_jacobian(log: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]:
    """
    Jlog(r), the inverse right Jacobian of SO(3) at a rotation vector r [rad]:
    log(R exp([d]x)) = r + Jlog(r) d + O(|d|^2).
    """

class PostureSolver:
    """
    The postural optimisation's damped Gauss-Newton iterations on a copy of a RobotModel
    (agonist.planning.PosturalOptimizer is its Python face and documents the method).
    Residuals are tuples (e, A, |e_p| [m], |e_r| [rad]), e = [p_d - p; log(R_d R^T)] and
    A = -de/dq = [J_v; Jlog J_w].
    """

    def __init__(self, model: RobotModel, frame: int, lower: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], upper: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], posture_weights: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], *, offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ..., orientation: bool = True, pose_weight: float = 1000.0, limit_weight: float = 2000.0, regularisation: float = 0.001, max_step: float = 0.1, limit_band: float = 0.05, position_precision: float = 1e-05, orientation_precision: float = 1e-05, position_tolerance: float = 0.001, orientation_tolerance: float = 0.017453292519943295) -> None:
        """
        lower, upper: the hard bounds [rad]; posture_weights: W [1/rad^2]; the rest as
        PosturalOptimizer's arguments of the same names.
        """

    @property
    def nv(self) -> int: ...

    @property
    def rows(self) -> int:
        """The rows of e and A: 6 with orientation, 3 without."""

    @property
    def residual(self) -> tuple:
        """The residual of the last evaluation."""

    @property
    def converged(self) -> bool:
        """The last residual is within the precisions."""

    @property
    def accepted(self) -> bool:
        """The last residual is within the tolerances."""

    def evaluate(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]) -> tuple:
        """The residual at q [rad] for the target position [m] and rotation."""

    def step(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], nominal: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], pull: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        q [rad] after one damped Gauss-Newton step from q with the pull to the nominal posture.
        """

    def converge(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], nominal: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], budget: int, pull: float, pulled_iterations: int) -> tuple:
        """
        (q [rad], iterations): iterates from q until the residual is within the precisions or
        the budget is spent; the first pulled_iterations pull by `pull`. See residual.
        """

    def track(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], positions: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], nominal: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], pulls: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], budget: int) -> tuple:
        """
        (q_ref (done x nv) [rad], A (done x rows * nv, each row-major)) along the targets
        `positions` (samples x 3) [m], warm-started from q; stops after the first sample whose
        residual is not accepted (see residual).
        """

def frame_references(model: RobotModel, frames: Sequence[int], offsets: Sequence[Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]], q: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], dq: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)]) -> list:
    """
    [(positions (N x 3) [m], rotations (N x 9, row-major), velocities J dq (N x 6) [m/s; rad/s])]
    of each frame's point at its offset [m] along q, dq (N x nv); updates the model.
    """

class ForceObserver:
    """
    The external force on a point of the arm estimated from the torques the motors applied
    and the model (a generalized-momentum observer; docs/theory.md, "Hand guiding").
    """

    def __init__(self, model: RobotModel, frame: str, offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ..., gain: float = 40.0, bias_time: float = 0.3, damping: float = 0.01, period: float = 0.001, interface_compensates_gravity: bool = True) -> None:
        """
        gain K_O [1/s], bias_time [s] (0, or > 6 / K_O + T: averaged after the first 6 / K_O, then
        subtracted), damping lambda of the least squares, period T [s]; offset [m] in the frame's axes.
        """

    def update(self, model: RobotModel, applied: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """
        One tick after model.update(q, dq), with the torque [N m] the motors applied over the last period;
        returns the wrench [N; N m] (world-aligned).
        """

    def reset(self) -> None: ...

    @property
    def ready(self) -> bool:
        """True once the bias is known."""

    @property
    def external_torque(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """tau_ext [N m], bias removed."""

    @property
    def wrench(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """[N; N m]."""

    @property
    def bias(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """[N m]."""

    @property
    def gain(self) -> float:
        """K_O [1/s]."""

class FrameAxis(enum.Enum):
    """A coordinate of a frame task, world-aligned."""

    x = 0

    y = 1

    z = 2

    rx = 3

    ry = 4

    rz = 5

class Node:
    """A node of the control tree (a task or a composition)."""

    @property
    def name(self) -> str: ...

    @property
    def nv(self) -> int:
        """The number of joints its torque spans."""

    @property
    def fault_reason(self) -> FaultReason:
        """The first fault of this node or its parts."""

    @property
    def stored_energy(self) -> float:
        """The storage of its laws at the last tick [J]."""

    @property
    def compensates_gravity(self) -> bool: ...

    def reset(self) -> None:
        """Forgets the laws' state and clears faults."""

    def last_torque(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """This node's torque at the last tick [N m]."""

    def own_telemetry(self) -> tuple:
        """
        (layout, values) of this node's own telemetry at the last tick (a copy).
        """

    def tick(self, model: RobotModel, force: float | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Ticks this node alone on the model's current state (after model.update) and returns its
        torque [N m]; a Controller does this for a whole tree, with the fault checks.
        """

class Task(Node):
    """A node with a Jacobian: its torque is J^T h."""

    @property
    def rows(self) -> int:
        """The number of controlled coordinates."""

    def jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """J of the last tick (rows x nv)."""

    def set_governor(self, period: float, release_speed: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None:
        """
        Turns on the reference governor (docs/theory.md): control period T [s], release speed v_gov
        per row [m/s or rad/s] (inf: that row is not governed). The target the law sees is released
        towards the commanded one by at most (|v_d| + v_gov) T per tick and row, from the measured
        pose on the first tick after a reset.
        """

class PythonTask(Task):
    """The base of a task written in Python (see agonist.control.Task)."""

    def __init__(self, name: str, rows: int, nv: int) -> None: ...

class LawTask(Task):
    """A task driven by a core law."""

    def error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """e = x_d - x of the last tick."""

    @property
    def reference_power(self) -> float:
        """h . v_d [W] of the last tick."""

class FrameTask(LawTask):
    """A law on a frame's (or a point's) coordinates."""

    @overload
    def __init__(self, model: RobotModel, frame: str, law: FractalImpedance, axes: Sequence[FrameAxis], offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], orientation: OrientationError, name: str) -> None: ...

    @overload
    def __init__(self, model: RobotModel, frame: str, law: LinearImpedance, axes: Sequence[FrameAxis], offset: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], orientation: OrientationError, name: str) -> None: ...

    def set_target_position(self, position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    def set_target_rotation(self, rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]) -> None: ...

    def set_target_velocity(self, linear: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], angular: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    def set_axis_target(self, axis: int, value: float, velocity: float) -> None: ...

    @property
    def target_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None: ...

    @property
    def target_rotation(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')] | None: ...

    @property
    def target_velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """[v_d; w_d] in [m/s; rad/s]."""

    def measured_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """The controlled point's position at the last tick [m]."""

    @property
    def governed_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """
        The target position the law saw at the last tick [m] (the commanded one, projected out of
        the target's zones, without a governor).
        """

    @property
    def governor_active(self) -> bool:
        """Whether the governor held the target back at the last tick."""

    def set_target_zones(self, zones: Sequence[Zone], margin: float, hysteresis: float, blend: float = 0.0) -> None:
        """
        Projects the target out of keep-out zones and into keep-in ones by margin [m], a face held
        with hysteresis [m], the margin met over blend [m] (0 <= blend <= margin; 0: a hard
        projection, whose velocity turns a corner at the margin), before the governor; an empty
        list turns it off.
        """

    @property
    def target_projection_active(self) -> bool:
        """Whether the zones moved the target at the last tick."""

    @property
    def frame_index(self) -> int: ...

    def set_admittance(self, admittance: Admittance) -> None:
        """
        Hand guiding: the interaction force moves the target position through a copy of `admittance`
        (its options), after the zones' projection and before the governor. Set it before the controller
        is built, for its telemetry.
        """

    def set_interaction_force(self, force: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None:
        """
        The force [N] (world) the hand applies to the controlled point, read at the next tick.
        """

    @property
    def interaction_force(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """[N]."""

    @property
    def admittance(self) -> Admittance | None:
        """
        A copy of the task's admittance (its state at the last tick), or None without hand guiding.
        """

class JointTask(LawTask):
    """A law on joint coordinates."""

    @overload
    def __init__(self, model: RobotModel, law: FractalImpedance, joints: Sequence[int], name: str) -> None: ...

    @overload
    def __init__(self, model: RobotModel, law: LinearImpedance, joints: Sequence[int], name: str) -> None: ...

    def set_target_position(self, position: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> None: ...

    def set_target_velocity(self, velocity: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)]) -> None: ...

    def set_axis_target(self, axis: int, value: float, velocity: float) -> None: ...

    @property
    def target_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None: ...

    @property
    def target_velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def governed_target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """The joint target the law saw at the last tick [rad]."""

    @property
    def governor_active(self) -> bool: ...

class JointLimitBarrier(Task):
    """
    A passive spring-damper that acts only within `margin` of each joint limit.
    """

    def __init__(self, model: RobotModel, margin: float, stiffness: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], damping: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None, name: str = 'joint_limits') -> None: ...

    @property
    def margin(self) -> float:
        """delta [rad]."""

    @property
    def stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """k [N m/rad]."""

    @property
    def damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """b [N m s/rad] at the limit."""

    def distance(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Each joint's distance to its nearer limit at the last tick [rad]."""

    @staticmethod
    def default_stiffness(torque_limits: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], margin: float) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """k = 0.2 tau_max / delta [N m/rad]."""

class LinkCapsule:
    """
    A link as a capsule: a segment [m] in a frame's coordinates and a radius [m].
    """

    def __init__(self, frame: str, start: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], end: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], radius: float) -> None: ...

    @property
    def frame(self) -> str: ...

    @property
    def start(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """[m], in the frame."""

    @property
    def end(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """[m], in the frame."""

    @property
    def radius(self) -> float:
        """[m]."""

class ZoneBarrier(Task):
    """
    Keep-out and keep-in zones against link capsules: a passive, bounded barrier on the
    nearest points of every (capsule, zone) pair (docs/theory.md, "Zones").
    """

    def __init__(self, model: RobotModel, capsules: Sequence[LinkCapsule], zones: Sequence[Zone], margin: float = 0.05, max_force: float = 50.0, stiffness: float = 0.0, damping: float = -1.0, name: str = 'zones') -> None:
        """
        margin delta [m], max_force F_max [N], stiffness k [N/m] (0: F_max / delta), damping b [N s/m]
        (negative: 0.05 s x k).
        """

    @property
    def capsules(self) -> list[LinkCapsule]: ...

    @property
    def zones(self) -> list[Zone]: ...

    @property
    def margin(self) -> float:
        """delta [m]."""

    @property
    def max_force(self) -> float:
        """F_max [N]."""

    @property
    def stiffness(self) -> float:
        """k [N/m]."""

    @property
    def damping(self) -> float:
        """b [N s/m]."""

    def clearance(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """
        Each pair's clearance at the last tick [m] (capsule i, zone j at i * zones + j).
        """

    def force(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """Each pair's force along its normal at the last tick [N]."""

    def spring_force(self, clearance: float) -> float:
        """f(d) [N] for a clearance d [m]."""

    def potential(self, clearance: float) -> float:
        """V(d) [J] for a clearance d [m]."""

class Weighting(enum.Enum):
    """The weighting W of a nullspace projection (paper 002 Table I)."""

    none = 0
    """W^-1 = 0: N = I (a superposition)."""

    identity = 1
    """W = I."""

    mass = 2
    """W = M(q) of the model, per tick."""

    matrix = 3
    """A constant symmetric positive definite W (B_q, K_q, ...)."""

class GravityCompensation(Node):
    """tau = g(q) of the model."""

    def __init__(self, model: RobotModel) -> None: ...

class Composition(Node):
    """A node made of other nodes."""

    @property
    def gravity_compensation(self) -> bool: ...

class Superposition(Composition):
    """tau = sum_i tau_i (+ g(q))."""

    def __init__(self, parts: Sequence[Node], gravity_compensation: bool = False) -> None: ...

class _ProjectedOne(Composition):
    pass

class NullspaceProjection(_ProjectedOne):
    """tau = tau_1 + N tau_2 (+ g(q)), N = I - J^T (J#)^T (paper 002)."""

    def __init__(self, primary: Sequence[Task], secondary: Sequence[Node], weighting: Weighting, matrix: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')] | None = None, gravity_compensation: bool = False, singular_threshold: float = 1e-06, max_damping: float = 1e-06) -> None: ...

    @property
    def nullspace(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """N of the last tick."""

    @property
    def conditioning(self) -> float:
        """
        The conditioning of J W^-1 J^T at the last tick (see NullspaceProjector.conditioning).
        """

    @property
    def conditioning_is_estimate(self) -> bool:
        """True when `conditioning` is the Cholesky fast path's 1-norm bound."""

    @property
    def generalized_inverse_transpose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """(J#)^T of the last tick (rows x nv)."""

    @property
    def damping(self) -> float:
        """lambda^2 of the last tick (0 away from singularities)."""

    @property
    def weighting(self) -> Weighting: ...

class _ProjectedLevels(Composition):
    pass

class Hierarchy(_ProjectedLevels):
    """
    Successive projection: tau = tau_1 + N_1 tau_2 + N_12 tau_3 + ... (+ g(q)).
    """

    def __init__(self, upper_levels: Sequence[Sequence[Task]], last_level: Sequence[Node], weighting: Weighting, matrix: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')] | None = None, gravity_compensation: bool = False, singular_threshold: float = 1e-06, max_damping: float = 1e-06) -> None: ...

    def nullspace(self, k: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """The projector into the nullspace of levels 1..k+1 at the last tick."""

    @property
    def weighting(self) -> Weighting: ...

class ForceFeedback(Node):
    """
    A task whose axis reference is adapted by haptic exploration (paper 001 Alg. 2).
    """

    def __init__(self, task: Task, desired_force: float, contact_offset: float = 0.0, axis: int = 0, sigma: float = 0.01, period: float = 0.001) -> None: ...

    @property
    def period(self) -> float: ...

    @property
    def haptic(self) -> HapticExploration: ...

    @property
    def axis(self) -> int: ...

class CartesianImpedance(Composition):
    """
    Franka's Cartesian impedance example: tau = J^T F + (I - J^T (J^T)^#) tau_ns (+ C(q, dq) dq),
    J^# = J^T (J J^T + lambda^2 I)^-1 (lambda = pseudo_inverse_damping); no gravity term.
    """

    def __init__(self, task: Task, posture: Node, pseudo_inverse_damping: float = 0.2, coriolis: bool = True) -> None: ...

    @property
    def nullspace(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """N = I - J^T (J J^T + lambda^2 I)^-1 J of the last tick."""

    @property
    def pseudo_inverse_damping(self) -> float:
        """lambda."""

    @property
    def coriolis(self) -> bool: ...

class Controller:
    """
    The per-tick root over a tree: torque(q, dq, force, sequence) updates the model,
    ticks the tree and returns the torque [N m], or the safe output (g(q) of the last
    good tick when the tree compensates gravity, else 0) with a latched fault_reason.
    """

    @overload
    def __init__(self, model: RobotModel, root: Node) -> None: ...

    @overload
    def __init__(self, model: RobotModel, root: Node, output_stage: OutputStage, predict_lost_states: bool = True) -> None:
        """
        A controller whose output goes through a new output stage with the options of `output_stage`;
        with predict_lost_states a repeated state sequence is replaced by the prediction from the last
        fresh state (q + dq T per missed tick).
        """

    @staticmethod
    def _borrowing(model: RobotModel, root: Node) -> Controller:
        """
        A controller that does not own its root (the root must outlive it: for a composition that
        keeps its own controller without a reference cycle).
        """

    def torque(self, q: object, dq: object, force: float | None = None, sequence: int = 0) -> NDArray[numpy.float64]:
        """
        One tick: q [rad], dq [rad/s] (array-likes; a wrong size raises ConfigError), the force
        reading (None when the world has none) and the state's sequence number. Returns the joint
        torque [N m]; always finite.
        """

    def set_force_observer(self, task: FrameTask, gain: float = 40.0, bias_time: float = 0.3, damping: float = 0.01, period: float = 0.001, interface_compensates_gravity: bool = True) -> None:
        """
        Hand guiding on the model's estimate: a ForceObserver at the frame task's point (its admittance
        set) sets the task's interaction force every tick from the commands sent and the state.
        """

    @property
    def force_observer(self) -> ForceObserver | None:
        """A copy of the force observer (its state at the last tick), or None."""

    @property
    def fault_reason(self) -> FaultReason: ...

    @property
    def has_output_stage(self) -> bool: ...

    @property
    def output_stage_counts(self) -> OutputStageCounts | None:
        """
        How many ticks each stage of the output stage acted on (None without one).
        """

    @property
    def output_status(self) -> OutputStatus | None:
        """The output stage's warnings of the last tick (None without one)."""

    @property
    def safe_phase(self) -> SafePhase:
        """
        The output stage's safe-mode phase (none without one or while healthy).
        """

    def stop(self) -> None:
        """
        The stop button: latches stop_requested; the output stage holds the pose, then settles.
        """

    def restart_output_stage(self) -> None:
        """
        A new soft start and counts from zero (no effect without an output stage).
        """

    def reset(self) -> None:
        """Clears the fault and resets every law."""

    def clear_fault(self) -> None:
        """Clears the latched reason only."""

    @property
    def stored_energy(self) -> float: ...

    @property
    def compensates_gravity(self) -> bool: ...

    @property
    def telemetry(self) -> Annotated[NDArray[numpy.float64], dict(writable=False)]:
        """
        This tick's telemetry, one vector (a view, not a copy), laid out by telemetry_layout.
        """

    @property
    def telemetry_layout(self) -> list:
        """
        (name, offset, size, boolean, scalar) per block of the telemetry vector.
        """

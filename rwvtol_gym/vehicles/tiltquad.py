"""Quadrotor with tilting propellers (report §3.4; Ryll, Bülthoff, Robuffo Giordano, ICRA 2012).

Four propeller groups sit at the ends of a "+" frame; each can be tilted about its arm by a servo. With the
four tilt angles the vehicle is fully actuated: position and attitude can be controlled independently.

Frames (docs/physics.md, Conventions): world z up (gravity −z); body x forward, y left, z up; ``R`` maps body →
world; ``ω`` are body rates and ``Ṙ = R·S(ω)`` (the report's ``Ṙ = S(ω)R`` is wrong for body rates,
docs/physics.md §0.1). Propeller ``i = 1..4`` has the frame ``R_Pi = Rz((i−1)π/2)·Rx(α_i)`` and the origin
``O_Pi = Rz((i−1)π/2)·(L, 0, 0)`` in body axes; it tilts about its own x axis (the arm) and spins about its
own z axis.

Model (docs/physics.md §3, the report's simplified model with its typos corrected)::

    thrust of propeller i      f_i = σ_i·k_f·w_i·R_Pi·e3,      σ = (+1, −1, +1, −1)
    drag torque of propeller i t_i = −k_m·w_i·R_Pi·e3
    F(α)·w = Σ f_i,   τ(α)·w = Σ (O_Pi × f_i + t_i)      (built from this geometry, not typed in)
    p̈ = −g·e3 + R·F(α)·w/m
    ω̇ = I⁻¹(τ(α)·w − ω×Iω)          (Ryll's simplified model drops ω×Iω; it is kept here)
    α̇ = w_α                         (zeroed where a tilt stop is reached, see below)
    Ṙ = R·S(ω)

Inputs of the model (``INPUT_NAMES``): ``w ∈ R⁴`` signed squared spin speeds ``w_i = ω̄_i·|ω̄_i|`` (rad²/s²;
the report calls them "ω", which clashes with the body rates) and the tilt rates ``w_α = α̇ ∈ R⁴`` (rad/s).
The gyroscopic and inertial effects of the propeller groups are neglected, as in the report (§3.4.2).

The env's physical command (``command_bounds``) is different: four rotor speed MAGNITUDES
``ω̄_i ∈ [ω_min, ω_max]`` (rad/s) and four tilt rates in ``[−α̇_max, α̇_max]`` (rad/s). Each propeller spins
in its own fixed direction σ_i, so ``w_i = σ_i·ω̄_i²``; at hover ``w = w_h·(+1, −1, +1, −1)``.

Tilt stops: a servo cannot drive a propeller past ``|α_i| = tilt_limit``. In :func:`derivative` a tilt rate
that pushes an angle at (or beyond) its stop further out is zeroed; a rate back towards the centre passes.
Because the stop is applied to the rate, a fixed-step integrator can overshoot it within one step by at most
``dt·|α̇|`` (6 mrad at 1 ms and 6 rad/s for the realistic preset); the overshoot never grows afterwards.
The tilt-rate bound ``tilt_rate_limit`` is a bound of the COMMAND (:func:`command_to_inputs` clips to it);
:func:`derivative` applies whatever model input it is given, so a controller can be simulated unsaturated.

Implementation. The allocation and the dynamics are written once, in numba-compiled kernels over one propeller
and one state row (``_propeller_columns``, ``_derivative_row``); :func:`force_matrix` and its siblings,
:func:`effective_tilt_rates`, :func:`derivative` and :func:`integrate_rows` (compiled RK4 with :func:`project`,
the envs' hot path) are thin batch-first wrappers over compiled loops across rows. An optional external wrench
(world force ``f``, body torque) adds ``f`` to ``m p̈`` and the torque to ``I ω̇``.

State layout (``STATE_SIZE = 22``):

    ======  ===========================================  =========
    Index   Quantity                                     Unit
    ======  ===========================================  =========
    0:3     position p, world                            m
    3:6     velocity ṗ, world                            m/s
    6:15    R (body → world), row-major                  –
    15:18   body rates ω                                 rad/s
    18:22   tilt angles α_1..α_4                         rad
    ======  ===========================================  =========

Input layout (``INPUT_SIZE = 8``): ``w_1..w_4`` (rad²/s², signed), ``w_α1..w_α4`` (rad/s).

Sources of the parameters:
- ``report``: the author's own parameter file behind the report (GitHub ``zlingBryan/GIT_RWVTOLs``, via
  docs/physics.md §4): m 0.65, I = diag(7.5e−5, 7.5e−5, 1.3e−5), L 0.1, k_f 0.3, k_m 0.1 in normalised units
  (k_f = 0.3 is not a physical propeller). The report states no actuator limits; the preset's limits are
  chosen wide so that they never bind on the report's task: ω̄ ∈ [0.1, 10] (hover ω̄ ≈ 2.31, so up to 19×
  hover thrust), |α| ≤ π/2 (thrust horizontal), |α̇| ≤ 50 rad/s (the DFL baseline on that task uses
  ω̄ ∈ [0.91, 3.21], |α| ≤ 0.25 rad, |α̇| ≤ 1.53 rad/s). Its drag-to-thrust-moment ratio k_m/(L·k_f) = 3.3
  (0.18 for the realistic preset) is unphysical: a static tilted hover exists only up to about 0.13 rad of
  roll or pitch before propeller 1 (or 4) would have to stop (:func:`tilted_hover_inputs`).
- ``realistic``: derived from a public NMPC tilting-quadrotor model (docs/physics.md §4, unverified against Ryll's
  airframe): m 2.62 kg, I ≈ diag(0.0302, 0.0302, 0.0596) kg·m², L 0.2828 m, k_f 1.758e−5 N·s², k_m 8.79e−7
  N·m·s², ω̄ ∈ [0.1, 1]·1047 rad/s, |α| ≤ π/3, |α̇| ≤ 6 rad/s; hover ω̄ ≈ 604.6 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
from numba import njit, prange
from scipy.optimize import minimize

from rwvtol_gym.integrators import (
    RK4_WORK_ROWS,
    control_row,
    evaluate_compiled,
    integrate_compiled,
    map_rows,
    params_rows,
    rk4_row,
    rk4_rows,
    row_kernel,
    row_loop,
)
from rwvtol_gym.spatial import rot_x, rot_z
from rwvtol_gym.vehicles._compiled import concatenate_blocks, project_rotation
from rwvtol_gym.vehicles._compiled import kinematics as _kinematics

STATE_SIZE = 22
INPUT_SIZE = 8
INPUT_NAMES = (
    "w_1",
    "w_2",
    "w_3",
    "w_4",
    "tilt_rate_1",
    "tilt_rate_2",
    "tilt_rate_3",
    "tilt_rate_4",
)
COMMAND_NAMES = (
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "rotor_speed_4",
    "tilt_rate_1",
    "tilt_rate_2",
    "tilt_rate_3",
    "tilt_rate_4",
)

#: Spin direction of each propeller along its own z axis (the sign of ``w_i`` at hover).
SPIN_DIRECTIONS = np.array([1.0, -1.0, 1.0, -1.0])
#: Azimuth of arm i, (i−1)·π/2.
ARM_ANGLES = np.arange(4) * (np.pi / 2.0)

_P, _V, _R, _W, _A = slice(0, 3), slice(3, 6), slice(6, 15), slice(15, 18), slice(18, 22)
_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Params:
    """Physical parameters of the tilting-propeller quadrotor (see the module docstring for sources)."""

    mass: float  # m, kg
    inertia_xx: float  # I_B[0, 0], kg·m²
    inertia_yy: float  # I_B[1, 1], kg·m²
    inertia_zz: float  # I_B[2, 2], kg·m²
    arm_length: float  # L, distance CoM → propeller group, m
    thrust_coefficient: float  # k_f, N·s² (thrust per unit w)
    drag_coefficient: float  # k_m, N·m·s² (reaction torque per unit w)
    rotor_speed_min: float  # ω_min, smallest rotor speed magnitude, rad/s
    rotor_speed_max: float  # ω_max, largest rotor speed magnitude, rad/s
    tilt_limit: float  # α_max, |α_i| <= α_max, rad
    tilt_rate_limit: float  # α̇_max, |α̇_i| <= α̇_max in the command, rad/s
    gravity: float = 9.81  # g, m/s²

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            # Real numbers only: np.isfinite would raise a bare TypeError on a string and accept a complex.
            real = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)
            if not (real and np.isfinite(value)):
                raise ValueError(f"Params.{f.name} must be a finite real number, got {value!r}")
        positive = (
            "mass",
            "inertia_xx",
            "inertia_yy",
            "inertia_zz",
            "arm_length",
            "thrust_coefficient",
            "rotor_speed_max",
            "tilt_rate_limit",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"Params.{name} must be > 0, got {getattr(self, name)}")
        if self.drag_coefficient < 0.0:
            raise ValueError(f"Params.drag_coefficient must be >= 0, got {self.drag_coefficient}")
        if self.gravity < 0.0:
            raise ValueError(f"Params.gravity must be >= 0, got {self.gravity}")
        if not 0.0 <= self.rotor_speed_min < self.rotor_speed_max:
            raise ValueError(
                f"Params.rotor_speed_min must be in [0, rotor_speed_max={self.rotor_speed_max}), "
                f"got {self.rotor_speed_min}"
            )
        if not 0.0 < self.tilt_limit <= np.pi:
            raise ValueError(f"Params.tilt_limit must be in (0, pi], got {self.tilt_limit}")
        # The principal moments of a rigid body obey the triangle inequality.
        Ixx, Iyy, Izz = self.inertia_xx, self.inertia_yy, self.inertia_zz
        if Ixx > Iyy + Izz or Iyy > Ixx + Izz or Izz > Ixx + Iyy:
            raise ValueError(
                "Params.inertia_xx/inertia_yy/inertia_zz must satisfy the triangle inequality "
                f"(each <= sum of the others), got ({Ixx}, {Iyy}, {Izz})"
            )
        if self.rotor_speed_max**2 < self.hover_w:
            raise ValueError(
                f"Params.rotor_speed_max must be >= the hover speed {np.sqrt(self.hover_w):.6g} rad/s, "
                f"got {self.rotor_speed_max}"
            )

    @property
    def inertia(self) -> np.ndarray:
        """Body inertia matrix I_B (kg·m²), shape ``(3, 3)``."""
        return np.diag([self.inertia_xx, self.inertia_yy, self.inertia_zz])

    @property
    def inertia_inv(self) -> np.ndarray:
        """I_B⁻¹, shape ``(3, 3)``."""
        return np.diag([1.0 / self.inertia_xx, 1.0 / self.inertia_yy, 1.0 / self.inertia_zz])

    @property
    def hover_w(self) -> float:
        """w_h = m·g/(4·k_f) (rad²/s²): each propeller's |w| at level hover."""
        return self.mass * self.gravity / (4.0 * self.thrust_coefficient)

    @property
    def hover_rotor_speed(self) -> float:
        """ω̄_h = √w_h (rad/s)."""
        return float(np.sqrt(self.hover_w))


PRESETS: dict[str, Params] = {
    "report": Params(
        mass=0.65,
        inertia_xx=7.5e-5,
        inertia_yy=7.5e-5,
        inertia_zz=1.3e-5,
        arm_length=0.1,
        thrust_coefficient=0.3,
        drag_coefficient=0.1,
        rotor_speed_min=0.1,
        rotor_speed_max=10.0,
        tilt_limit=np.pi / 2.0,
        tilt_rate_limit=50.0,
    ),
    "realistic": Params(
        mass=2.62,
        inertia_xx=0.0302,
        inertia_yy=0.0302,
        inertia_zz=0.0596,
        arm_length=0.2828,
        thrust_coefficient=1.758e-5,
        drag_coefficient=8.79e-7,
        rotor_speed_min=104.7,
        rotor_speed_max=1047.0,
        tilt_limit=np.pi / 3.0,
        tilt_rate_limit=6.0,
    ),
}


def get_params(name_or_params: str | Params) -> Params:
    """The preset called ``name_or_params``, or the given ``Params`` unchanged.

    Raises:
        ValueError: For an unknown preset name (the message lists the known ones).
    """
    if isinstance(name_or_params, Params):
        return name_or_params
    if name_or_params not in PRESETS:
        raise ValueError(f"unknown tiltquad preset {name_or_params!r}; known: {sorted(PRESETS)}")
    return PRESETS[name_or_params]


# --------------------------------------------------------------------------------------------------------
# Geometry: propeller frames and the allocation matrices F(α), τ(α)
# --------------------------------------------------------------------------------------------------------


#: Rz((i−1)π/2) for the four arms, shape (4, 3, 3).
_ARM_ROTATIONS = rot_z(ARM_ANGLES)


def propeller_rotations(alpha: np.ndarray) -> np.ndarray:
    """Propeller frames ``R_Pi = Rz((i−1)π/2)·Rx(α_i)`` in body axes.

    Args:
        alpha: Tilt angles (rad), shape ``(..., 4)``.

    Returns:
        Rotations, shape ``(..., 4, 3, 3)``.
    """
    return _ARM_ROTATIONS @ rot_x(np.asarray(alpha, dtype=float))


def propeller_positions(params: Params) -> np.ndarray:
    """Propeller-group origins ``O_Pi = Rz((i−1)π/2)·(L, 0, 0)`` in body axes (m), shape ``(4, 3)``."""
    return _ARM_ROTATIONS @ np.array([params.arm_length, 0.0, 0.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` over the last axis (np.cross is slow for small batched arrays: it moves axes)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


# The allocation and the dynamics are compiled (numba) per-row kernels: the public batch-first functions are
# thin wrappers over compiled row loops, so F(α), τ(α) and their derivatives have one implementation, which
# the dynamics kernel shares. Parameters reach the kernels as one packed float64 vector.
(_MASS, _GRAV, _IXX, _IYY, _IZZ, _ARM, _KF, _KM, _TILT_LIMIT) = range(9)
#: Where the command bounds of :func:`command_bounds` start in the vector (low, then high; 8 entries each).
_CMD_LOW, _CMD_HIGH = 9, 9 + INPUT_SIZE
_PVEC_SIZE = 9 + 2 * INPUT_SIZE
#: Columns of Rz_i for the kernels: Rz_i e1 = (cos θ_i, sin θ_i, 0) and Rz_i e2 = (−sin θ_i, cos θ_i, 0), from
#: the same ``_ARM_ROTATIONS`` (so cos(π/2) is the same rounded 6e−17 everywhere).
_ARM_E1 = np.ascontiguousarray(_ARM_ROTATIONS[:, :, 0])
_ARM_E2 = np.ascontiguousarray(_ARM_ROTATIONS[:, :, 1])
_SPINS = np.ascontiguousarray(SPIN_DIRECTIONS)


@lru_cache(maxsize=64)
def params_vector(params: Params) -> np.ndarray:
    """The parameters as the kernels read them: a read-only float64 vector (cached per ``Params``)."""
    p = params
    low, high = _command_bounds(params)
    scalars = [p.mass, p.gravity, p.inertia_xx, p.inertia_yy, p.inertia_zz, p.arm_length, p.thrust_coefficient,
               p.drag_coefficient, p.tilt_limit]  # fmt: skip
    vec = np.concatenate([scalars, low, high]).astype(np.float64)
    vec.setflags(write=False)
    return vec


@row_kernel
def _propeller_columns(alpha: float, i: int, p: np.ndarray, derivative: bool) -> tuple[float, ...]:
    """Force and torque per unit ``w_i`` of propeller ``i`` at tilt ``alpha``: ``(f_x, f_y, f_z, τ_x, τ_y, τ_z)``.

    Force ``σ_i k_f n_i``; torque ``O_Pi × σ_i k_f n_i − k_m n_i``, with the spin axis
    ``n_i = R_Pi e3 = Rz_i·(0, −sin α_i, cos α_i) = −sin α_i Rz_i e2 + cos α_i e3``. Both are linear in
    ``n_i``, so ``derivative=True`` gives the α-derivatives by feeding ``∂n_i/∂α_i = −R_Pi e2
    = −cos α_i Rz_i e2 − sin α_i e3``.
    """
    s, c = math.sin(alpha), math.cos(alpha)
    if derivative:
        a2, a3 = -c, -s
    else:
        a2, a3 = -s, c
    nx = a2 * _ARM_E2[i, 0]
    ny = a2 * _ARM_E2[i, 1]
    nz = a2 * _ARM_E2[i, 2] + a3
    k = _SPINS[i] * p[_KF]
    fx, fy, fz = k * nx, k * ny, k * nz
    L = p[_ARM]
    ox, oy, oz = L * _ARM_E1[i, 0], L * _ARM_E1[i, 1], L * _ARM_E1[i, 2]  # O_Pi = Rz_i (L, 0, 0)
    km = p[_KM]
    tx = oy * fz - oz * fy - km * nx
    ty = oz * fx - ox * fz - km * ny
    tz = ox * fy - oy * fx - km * nz
    return fx, fy, fz, tx, ty, tz


@row_kernel
def _columns_rows(alpha: np.ndarray, p: np.ndarray, derivative: bool, F: np.ndarray, tau: np.ndarray) -> None:
    # F[r], tau[r] (3, 4) for each row r of alpha (N, 4).
    for r in range(alpha.shape[0]):
        for i in range(4):
            fx, fy, fz, tx, ty, tz = _propeller_columns(alpha[r, i], i, p, derivative)
            F[r, 0, i], F[r, 1, i], F[r, 2, i] = fx, fy, fz
            tau[r, 0, i], tau[r, 1, i], tau[r, 2, i] = tx, ty, tz


def _columns(alpha: np.ndarray, params: Params, derivative: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(F(α), τ(α))`` (or their α-derivatives), each ``(..., 3, 4)``."""
    a = np.asarray(alpha, dtype=np.float64)
    if a.shape[-1:] != (4,):
        raise ValueError(f"alpha must have 4 entries in its last axis, got shape {a.shape}")
    batch = a.shape[:-1]
    rows = np.ascontiguousarray(a.reshape(-1, 4))
    F = np.empty((rows.shape[0], 3, 4))
    tau = np.empty((rows.shape[0], 3, 4))
    _columns_rows(rows, params_vector(params), derivative, F, tau)
    return F.reshape(batch + (3, 4)), tau.reshape(batch + (3, 4))


def allocation_matrices(alpha: np.ndarray, params: Params) -> tuple[np.ndarray, ...]:
    """``(F, τ, D_F, D_τ)`` in one call, each ``(..., 3, 4)`` (what the DFL controller needs together)."""
    return _columns(alpha, params) + _columns(alpha, params, derivative=True)


def force_matrix(alpha: np.ndarray, params: Params) -> np.ndarray:
    """F(α): body force per unit ``w`` (N per rad²/s²), so the body force is ``F(α)·w``.

    Args:
        alpha: Tilt angles (rad), shape ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        F, shape ``(..., 3, 4)``.
    """
    return _columns(alpha, params)[0]


def torque_matrix(alpha: np.ndarray, params: Params) -> np.ndarray:
    """τ(α): body torque about the CoM per unit ``w`` (thrust moments plus drag torques), ``(..., 3, 4)``."""
    return _columns(alpha, params)[1]


def force_matrix_derivative(alpha: np.ndarray, params: Params) -> np.ndarray:
    """D_F(α): column i is ∂(column i of F)/∂α_i (column i of F depends on α_i only), ``(..., 3, 4)``."""
    return _columns(alpha, params, derivative=True)[0]


def torque_matrix_derivative(alpha: np.ndarray, params: Params) -> np.ndarray:
    """D_τ(α): column i is ∂(column i of τ)/∂α_i, shape ``(..., 3, 4)``."""
    return _columns(alpha, params, derivative=True)[1]


@lru_cache(maxsize=64)
def static_allocation_pinv(params: Params) -> np.ndarray:
    """``M⁺`` (8×6) of the static allocation ``(f_B; τ) = M (c; s)``, read-only.

    Propeller i's thrust and drag torque are linear in its spin axis ``n_i = −sin α_i Rz_i e2 + cos α_i e3``,
    hence in the eight virtual inputs ``c_i = w_i cos α_i`` and ``s_i = w_i sin α_i``: the body wrench is
    ``M (c; s)`` with the CONSTANT ``M = [[F(0), D_F(0)], [τ(0), D_τ(0)]]`` (the allocation columns and their
    α-derivatives at α = 0). Ryll et al. (2016) allocate an over-actuated tilt-rotor this way.
    """
    F0, tau0, DF0, Dtau0 = allocation_matrices(np.zeros(4), params)
    P = np.linalg.pinv(np.block([[F0, DF0], [tau0, Dtau0]]))
    P.setflags(write=False)
    return P


def static_allocation(
    body_force: np.ndarray, torque: np.ndarray, params: Params
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The minimum-norm virtual inputs of a body wrench and the tilts that realise them, batch-first.

    Args:
        body_force: f_B (N, body axes), ``(..., 3)``.
        torque: τ (N·m, body axes), ``(..., 3)``.
        params: Vehicle parameters.

    Returns:
        ``(c, s, α_d)``, each ``(..., 4)``: ``(c; s) = M⁺ (f_B; τ)`` (see :func:`static_allocation_pinv`)
        and ``α_d,i = atan2(σ_i s_i, σ_i c_i)`` clipped to the tilt stops. At α = α_d propeller i realises
        ``(c_i, s_i)`` with the spin ``w_i = σ_i·‖(c_i, s_i)‖`` in its own direction.
    """
    wrench = np.concatenate([np.asarray(body_force, dtype=float), np.asarray(torque, dtype=float)], axis=-1)
    u = np.sum(static_allocation_pinv(params) * wrench[..., None, :], axis=-1)
    c, s = u[..., :4], u[..., 4:]
    limit = params.tilt_limit
    alpha_d = np.clip(np.arctan2(SPIN_DIRECTIONS * s, SPIN_DIRECTIONS * c), -limit, limit)
    return c, s, alpha_d


def _tilt_stop_margins(u: np.ndarray, limit: float) -> np.ndarray:
    """``(..., 8)`` margins that are all ≥ 0 exactly where every ``α_i = atan2(σ_i s_i, σ_i c_i)`` of the virtual
    inputs ``u = (c; s)`` lies within ``±limit`` (≤ π/2): ``sin(limit)·σc ∓ cos(limit)·σs``, linear in ``u``."""
    c, s = SPIN_DIRECTIONS * u[..., :4], SPIN_DIRECTIONS * u[..., 4:]
    return np.concatenate([np.sin(limit) * c - np.cos(limit) * s, np.sin(limit) * c + np.cos(limit) * s], axis=-1)


def _largest_feasible_scale(base: np.ndarray, extra: np.ndarray) -> np.ndarray:
    """The largest ``λ ∈ [0, 1]`` with ``base + λ·extra ≥ 0`` in every column, ``(...,)``; 0 where ``base`` has a
    negative entry (then no λ is feasible, and the caller keeps what it had)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(extra < 0.0, base / -extra, np.inf)
    lam = np.clip(np.min(bound, axis=-1), 0.0, 1.0)
    return np.where(np.all(base >= 0.0, axis=-1), lam, 0.0)


def prioritised_allocation(
    body_force: np.ndarray, torque: np.ndarray, params: Params
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`static_allocation` with priorities: the wrench scaled back until the tilts lie within the stops.

    The minimum-norm ``(c; s) = M⁺ (f_B; τ)`` asks for tilts beyond ``±tilt_limit`` when the body force has a
    large sideways part; clipping them (what :func:`static_allocation` does) realises a different force AND
    torque, so an attitude loop that asks for more torque can lose the attitude altogether (in the 27 crashes of
    the five TD3 TiltQuad-Hover agents trained on it, 200 episodes each, the tilts asked for were clipped in a
    median 68 % of the steps, against 8-10 % early in the episodes that did not crash; docs/learning.md).
    Here, as in prioritised control allocation (Johansen and Fossen, "Control allocation - a survey",
    Automatica 2013), the body-z force comes first, then the torque, then the sideways force:
    ``(c; s) = u_z + μ u_τ + λ u_xy`` with ``u_z = M⁺(0, 0, f_z; 0)``, ``u_τ = M⁺(0; τ)`` and
    ``u_xy = M⁺(f_x, f_y, 0; 0)``, and the largest ``μ``, then ``λ``, in [0, 1] that keep every tilt within the
    stops (the stop constraint is linear in ``(c; s)``, so each is a ratio test). Where the wrench is feasible,
    ``μ = λ = 1`` and the result is :func:`static_allocation`'s exactly; so it is where even ``u_z`` is not
    (``f_z ≤ 0``: no upward thrust to tilt).

    Args:
        body_force: f_B (N, body axes), ``(..., 3)``.
        torque: τ (N·m, body axes), ``(..., 3)``.
        params: Vehicle parameters; ``tilt_limit`` ≤ π/2 (beyond it the tilts allowed are not a convex set).

    Returns:
        ``(c, s, α_d)``, each ``(..., 4)``, as :func:`static_allocation`; ``α_d`` within the stops.

    Raises:
        ValueError: If ``params.tilt_limit`` exceeds π/2.
    """
    limit = params.tilt_limit
    if limit > np.pi / 2.0:
        raise ValueError(f"prioritised_allocation needs Params.tilt_limit <= pi/2, got {limit}")
    force = np.asarray(body_force, dtype=float)
    torque = np.asarray(torque, dtype=float)
    P = static_allocation_pinv(params)
    zero3 = np.zeros_like(force)
    sideways = force * [1.0, 1.0, 0.0]
    u_z = np.concatenate([force - sideways, zero3], axis=-1) @ P.T
    u_tau = np.concatenate([zero3, torque], axis=-1) @ P.T
    u_xy = np.concatenate([sideways, zero3], axis=-1) @ P.T
    m_z = _tilt_stop_margins(u_z, limit)
    mu = _largest_feasible_scale(m_z, _tilt_stop_margins(u_tau, limit))
    u = u_z + mu[..., None] * u_tau
    lam = _largest_feasible_scale(_tilt_stop_margins(u, limit), _tilt_stop_margins(u_xy, limit))
    u = u + lam[..., None] * u_xy
    c, s = u[..., :4], u[..., 4:]
    alpha_d = np.clip(np.arctan2(SPIN_DIRECTIONS * s, SPIN_DIRECTIONS * c), -limit, limit)
    # Where the wrench is feasible (μ = λ = 1) the sum above is M⁺W up to rounding: take static_allocation's
    # own numbers there, bit for bit, and where u_z is infeasible too.
    plain = ~np.all(m_z >= 0.0, axis=-1) | ((mu == 1.0) & (lam == 1.0))
    c0, s0, alpha0 = static_allocation(force, torque, params)
    keep = plain[..., None]
    return np.where(keep, c0, c), np.where(keep, s0, s), np.where(keep, alpha0, alpha_d)


def tilt_servo_rates(alpha_d: np.ndarray, alpha: np.ndarray, params: Params, gain: float, dt: float) -> np.ndarray:
    """Tilt rates of a proportional servo loop ``α̇ = k_α (α_d − α)`` toward desired tilts, ``(..., 4)``.

    Clipped to ``±tilt_rate_limit`` and so that ``α + dt·α̇`` stays within the tilt stops.

    Args:
        alpha_d: Desired tilts (rad), ``(..., 4)``.
        alpha: Present tilts (rad), ``(..., 4)``.
        params: Vehicle parameters.
        gain: k_α (1/s).
        dt: Control period (s) over which the rate is held.
    """
    alpha = np.asarray(alpha, dtype=float)
    limit = params.tilt_limit
    rate = np.clip(gain * (alpha_d - alpha), -params.tilt_rate_limit, params.tilt_rate_limit)
    return np.clip(rate, np.minimum((-limit - alpha) / dt, 0.0), np.maximum((limit - alpha) / dt, 0.0))


# --------------------------------------------------------------------------------------------------------
# State access and dynamics
# --------------------------------------------------------------------------------------------------------


def position(state: np.ndarray) -> np.ndarray:
    """World position p (m), shape ``(..., 3)``."""
    return np.asarray(state)[..., _P]


def velocity(state: np.ndarray) -> np.ndarray:
    """World velocity ṗ (m/s), shape ``(..., 3)``."""
    return np.asarray(state)[..., _V]


def rotation(state: np.ndarray) -> np.ndarray:
    """R (body → world), shape ``(..., 3, 3)``."""
    s = np.asarray(state)
    return s[..., _R].reshape(s.shape[:-1] + (3, 3))


def body_rates(state: np.ndarray) -> np.ndarray:
    """Body rates ω (rad/s), shape ``(..., 3)``."""
    return np.asarray(state)[..., _W]


def tilt_angles(state: np.ndarray) -> np.ndarray:
    """Tilt angles α (rad), shape ``(..., 4)``."""
    return np.asarray(state)[..., _A]


def make_state(
    position: np.ndarray,
    velocity: np.ndarray,
    rotation: np.ndarray,
    body_rates: np.ndarray,
    params: Params | None = None,
    tilt_angles: np.ndarray | None = None,
) -> np.ndarray:
    """Pack a state vector (layout in the module docstring); leading dimensions broadcast.

    Args:
        position: World position (m), ``(..., 3)``.
        velocity: World velocity (m/s), ``(..., 3)``.
        rotation: R body → world, ``(..., 3, 3)``.
        body_rates: ω (rad/s), ``(..., 3)``.
        params: Unused (the layout does not depend on parameters); kept for the common interface.
        tilt_angles: α (rad), ``(..., 4)``; zero (untilted) by default.

    Returns:
        States, shape ``(..., 22)``.
    """
    p = np.asarray(position, dtype=float)
    v = np.asarray(velocity, dtype=float)
    R = np.asarray(rotation, dtype=float)
    w = np.asarray(body_rates, dtype=float)
    a = np.zeros(4) if tilt_angles is None else np.asarray(tilt_angles, dtype=float)
    return concatenate_blocks([p, v, R.reshape(R.shape[:-2] + (9,)), w, a])


@row_kernel
def _effective_tilt_rate(alpha: float, rate: float, limit: float) -> float:
    # A servo at (or past) its stop cannot drive further out; a rate back towards the centre passes.
    if (alpha >= limit and rate > 0.0) or (alpha <= -limit and rate < 0.0):
        return 0.0
    return rate


@row_kernel
def _effective_tilt_rates_map(alpha: np.ndarray, rates: np.ndarray, limit: float, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        out[i] = _effective_tilt_rate(alpha[i], rates[i], limit)


def effective_tilt_rates(alpha: np.ndarray, tilt_rates: np.ndarray, params: Params) -> np.ndarray:
    """α̇ after the tilt stops: a rate pushing an angle at or past ``±tilt_limit`` further out is zeroed.

    Args:
        alpha: Tilt angles (rad), ``(..., 4)``.
        tilt_rates: Commanded tilt rates w_α (rad/s), ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        α̇ (rad/s), ``(..., 4)``.
    """
    alpha, rates = np.broadcast_arrays(np.asarray(alpha, dtype=np.float64), np.asarray(tilt_rates, dtype=np.float64))
    out = np.empty(alpha.shape)
    _effective_tilt_rates_map(
        np.ascontiguousarray(alpha).reshape(-1), np.ascontiguousarray(rates).reshape(-1), params.tilt_limit,
        out.reshape(-1),
    )  # fmt: skip
    return out


@row_kernel
def _derivative_row(x: np.ndarray, u: np.ndarray, e: np.ndarray, has_e: bool, p: np.ndarray, out: np.ndarray) -> None:
    """``ẋ`` of one state row into ``out``; ``e`` = (world force, body torque) added when ``has_e``."""
    # Body wrench of the four propeller groups (thrust + thrust moments + drag torques): F(α) w, τ(α) w.
    Fx = Fy = Fz = Tx = Ty = Tz = 0.0
    for i in range(4):
        fx, fy, fz, tx, ty, tz = _propeller_columns(x[18 + i], i, p, False)
        w = u[i]
        Fx += fx * w
        Fy += fy * w
        Fz += fz * w
        Tx += tx * w
        Ty += ty * w
        Tz += tz * w
    if has_e:
        Tx += e[3]
        Ty += e[4]
        Tz += e[5]
    m = p[_MASS]
    # p̈ = −g e3 + R F(α) w / m (+ f/m).
    out[0], out[1], out[2] = x[3], x[4], x[5]
    for r in range(3):
        out[3 + r] = (x[6 + 3 * r] * Fx + x[7 + 3 * r] * Fy + x[8 + 3 * r] * Fz) / m
    out[5] -= p[_GRAV]
    if has_e:
        out[3] += e[0] / m
        out[4] += e[1] / m
        out[5] += e[2] / m
    # Ṙ = R S(ω), row by row: (R S(ω))_r = (R_r1 ωz − R_r2 ωy, R_r2 ωx − R_r0 ωz, R_r0 ωy − R_r1 ωx).
    wx, wy, wz = x[15], x[16], x[17]
    for r in range(3):
        r0, r1, r2 = x[6 + 3 * r], x[7 + 3 * r], x[8 + 3 * r]
        out[6 + 3 * r] = r1 * wz - r2 * wy
        out[7 + 3 * r] = r2 * wx - r0 * wz
        out[8 + 3 * r] = r0 * wy - r1 * wx
    # ω̇ = I⁻¹(τ(α) w − ω × Iω) (I diagonal).
    Ixx, Iyy, Izz = p[_IXX], p[_IYY], p[_IZZ]
    hx, hy, hz = Ixx * wx, Iyy * wy, Izz * wz
    out[15] = (Tx - (wy * hz - wz * hy)) / Ixx
    out[16] = (Ty - (wz * hx - wx * hz)) / Iyy
    out[17] = (Tz - (wx * hy - wy * hx)) / Izz
    # α̇ = w_α, stopped at the tilt limits.
    for i in range(4):
        out[18 + i] = _effective_tilt_rate(x[18 + i], u[4 + i], p[_TILT_LIMIT])


@row_kernel
def _kinematics_row(x: np.ndarray, out: np.ndarray) -> None:
    for j in range(18):
        out[j] = x[j]


@row_kernel
def _kinematics_rows(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        _kinematics_row(x[i], out[i])


def kinematics(state: np.ndarray) -> np.ndarray:
    """World position, world velocity, R (row-major) and body rates in one array, ``(..., 18)``."""
    return _kinematics(_kinematics_rows, state)


@row_kernel
def _project_row(x: np.ndarray) -> None:
    project_rotation(x, 6)


@row_kernel
def _project_rows(rows: np.ndarray) -> None:
    for i in range(rows.shape[0]):
        project_rotation(rows[i], 6)


@row_kernel
def _derivative_rows(x, u, e, has_e, p, out):
    map_rows(_derivative_row, x, u, e, has_e, p, out)


@row_kernel
def _control_row(x, command, pc, p, dt, n_steps, work, kin):
    # One control period of one row for the env's fused step (rwvtol_gym.envs.core._control_steps): the command
    # mapped with the nominal vector pc, the physics on the row's own p.
    return control_row(_derivative_row, _project_row, _command_to_inputs_row, _kinematics_row, x, command, pc, p, dt,
                       n_steps, work, kin)  # fmt: skip


@row_loop
def _integrate_serial(x, u, e, has_e, p, dt, n_steps, diverged):
    rk4_rows(_derivative_row, _project_row, x, u, e, has_e, p, dt, n_steps, diverged)


@njit(cache=True, parallel=True, error_model="numpy")
def _integrate_parallel(x, u, e, has_e, p, dt, n_steps, diverged):
    work = np.empty((x.shape[0], RK4_WORK_ROWS, x.shape[1]))
    for i in prange(x.shape[0]):
        ui = u[i] if u.shape[0] > 1 else u[0]
        ei = e[i] if e.shape[0] > 1 else e[0]
        pi = p[i] if p.shape[0] > 1 else p[0]
        diverged[i] = rk4_row(_derivative_row, _project_row, x[i], ui, ei, has_e, pi, dt, n_steps, work[i])


def derivative(state: np.ndarray, inputs: np.ndarray, params: Params, external: np.ndarray | None = None) -> np.ndarray:
    """State derivative of the tilting quadrotor (equations in the module docstring).

    Args:
        state: States, shape ``(..., 22)``.
        inputs: ``(w_1..w_4, w_α1..w_α4)``, shape ``(..., 8)``: signed squared spin speeds (rad²/s²) and tilt
            rates (rad/s).
        params: Vehicle parameters.
        external: Optional external wrench ``(..., 6)``: a force in the WORLD frame (N) added to ``m p̈`` and
            a torque in the BODY frame (N·m) added to ``I ω̇``; ``None`` for none.

    Returns:
        ẋ, shape ``(..., 22)``.
    """
    return evaluate_compiled(_derivative_rows, state, inputs, external, params_vector(params), STATE_SIZE, INPUT_SIZE)


def integrate_rows(
    state: np.ndarray,
    inputs: np.ndarray,
    params: Params | np.ndarray,
    dt: float,
    n_steps: int = 1,
    external: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``n_steps`` compiled RK4 steps of ``dt``, each followed by :func:`project`, inputs and wrench held.

    Equals ``integrate(derivative, state, inputs, params, dt, n_steps, project)`` row by row (see
    :func:`rwvtol_gym.integrators.integrate_compiled`, which also documents the divergence flag).

    Args:
        state: States ``(N, 22)`` or ``(22,)``.
        inputs: Inputs ``(N, 8)`` or ``(8,)``.
        params: Vehicle parameters, or per-row parameter vectors ``(N, P)`` (rows of
            :func:`params_vector`, e.g. of each episode's randomised ``Params``), integrated in the same one
            compiled call.
        dt: Step (s).
        n_steps: Number of steps.
        external: External wrench ``(N, 6)`` or ``(6,)`` as in :func:`derivative`, or ``None``.

    Returns:
        ``(state, diverged)``.
    """
    return integrate_compiled(
        _integrate_serial, _integrate_parallel, state, inputs, params_rows(params, params_vector, _PVEC_SIZE), dt,
        n_steps, external,
    )  # fmt: skip


def project(state: np.ndarray) -> np.ndarray:
    """Re-orthonormalise R (nearest rotation: SVD with the determinant fix) after each integrator step.

    Computed by the compiled :func:`~rwvtol_gym.vehicles._compiled.project_rotation` (the same matrix as
    :func:`rwvtol_gym.spatial.project_to_so3`, by Newton–Schulz iteration near SO(3)), row by row.
    """
    s = np.array(state, dtype=float)
    rows = np.ascontiguousarray(s.reshape(-1, STATE_SIZE))
    _project_rows(rows)
    return rows.reshape(s.shape)


# --------------------------------------------------------------------------------------------------------
# Trim
# --------------------------------------------------------------------------------------------------------


def hover_state(params: Params, position: np.ndarray = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Level hover at ``position``: at rest, R = I, α = 0."""
    return make_state(position, np.zeros(3), np.eye(3), np.zeros(3), params)


def hover_inputs(params: Params) -> np.ndarray:
    """Trim inputs of :func:`hover_state`: ``w = w_h·(+1, −1, +1, −1)``, ``w_α = 0``; shape ``(8,)``.

    With α = 0 every thrust is ``k_f·w_h·e3`` (total m·g) and the drag torques ``∓k_m·w_h·e3`` cancel in pairs.
    """
    return np.concatenate([params.hover_w * SPIN_DIRECTIONS, np.zeros(4)])


def tilted_hover_inputs(rotation_d: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Tilt angles and inputs that hold the body at rest with attitude ``rotation_d``.

    Static equilibrium needs ``F(α)·w = m·g·g_B`` with ``g_B = R_dᵀe3`` and ``τ(α)·w = 0``: six equations in
    the eight unknowns ``x = (α, w/w_h)``. The two spare degrees of freedom are fixed by taking the trim
    NEAREST LEVEL HOVER, ``min ½‖x − (0, σ)‖²`` subject to the six equations, the tilt stops and every
    propeller spinning its own way with ``ω̄ ∈ [ω_min, ω_max]``. It is solved numerically with SLSQP
    (``scipy.optimize.minimize``, analytic constraint Jacobian ``[D_F·diag(w), F; D_τ·diag(w), τ]``),
    by continuation: ``g_B`` is moved from e3 to its target along the great circle in steps of at most
    0.05 rad, each solve warm-started from the previous trim, so the solver follows the branch that starts at
    level hover. A few minimum-norm Gauss-Newton steps then make the equations hold to round-off.

    For R_d = Rx(0.1) this gives α ≈ (−0.202, −0.005, +0.191, −0.005) on the realistic preset (docs/physics.md
    §3: (−0.20, ·, +0.19, ·)) and α ≈ (−0.116, −0.010, +0.218, −0.010) on the report preset, whose
    drag-to-thrust-moment ratio k_m/(L·k_f) = 3.3 is unphysically large (0.18 for the realistic preset).
    Only the tilt of the body z axis matters: yaw about world z needs no trim.

    Args:
        rotation_d: Desired attitude R_d (body → world), shape ``(3, 3)``.
        params: Vehicle parameters.

    Returns:
        ``(alpha, inputs)``: tilt angles (rad) ``(4,)`` and model inputs ``(8,)`` with ``w_α = 0``.

    Raises:
        ValueError: If ``rotation_d`` is not 3×3, or no trim is found within the tilt limits with every
            propeller spinning its own way at a speed in ``[ω_min, ω_max]``.
    """
    R_d = np.asarray(rotation_d, dtype=float)
    if R_d.shape != (3, 3):
        raise ValueError(f"rotation_d must have shape (3, 3), got {R_d.shape}")
    target = R_d.T @ _E3
    w_h = params.hover_w
    weight = params.mass * params.gravity
    # Torques are scaled by the thrust moment of the whole weight at the arm, so both blocks are O(1).
    torque_scale = weight * params.arm_length
    x_hover = np.concatenate([np.zeros(4), SPIN_DIRECTIONS])

    def equations(x: np.ndarray, gravity_body: np.ndarray) -> np.ndarray:
        F, tau = _columns(x[:4], params)
        w = x[4:] * w_h
        return np.concatenate([F @ w / weight - gravity_body, tau @ w / torque_scale])

    def jacobian(x: np.ndarray, gravity_body: np.ndarray | None = None) -> np.ndarray:
        F, tau, DF, Dtau = allocation_matrices(x[:4], params)
        w = x[4:] * w_h
        top = np.hstack([DF * w / weight, F * w_h / weight])
        bottom = np.hstack([Dtau * w / torque_scale, tau * w_h / torque_scale])
        return np.vstack([top, bottom])

    # Bounds: tilt stops, and each propeller spinning its own way within [ω_min², ω_max²].
    w_lo, w_hi = params.rotor_speed_min**2 / w_h, params.rotor_speed_max**2 / w_h
    w_bounds = [(w_lo, w_hi) if s > 0 else (-w_hi, -w_lo) for s in SPIN_DIRECTIONS]
    bounds = [(-params.tilt_limit, params.tilt_limit)] * 4 + w_bounds
    lo, hi = np.array(bounds).T

    # Great circle e3 -> target: axis e3 × target, angle between them.
    angle = float(np.arccos(np.clip(target[2], -1.0, 1.0)))
    axis = np.cross(_E3, target)
    axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 1e-15 else np.array([1.0, 0.0, 0.0])
    n_steps = max(1, int(np.ceil(angle / 0.05)))
    x = x_hover.copy()
    for k in range(1, n_steps + 1):
        a = angle * k / n_steps
        # Rodrigues rotation of e3 by a about axis (axis ⟂ e3).
        gravity_body = np.cos(a) * _E3 + np.sin(a) * np.cross(axis, _E3)
        result = minimize(
            lambda x: 0.5 * np.sum((x - x_hover) ** 2),
            x,
            jac=lambda x: x - x_hover,
            bounds=bounds,
            constraints={"type": "eq", "fun": equations, "jac": jacobian, "args": (gravity_body,)},
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 500},
        )
        if not result.success:
            break
        x = result.x
    else:
        for _ in range(3):
            x = x - np.linalg.lstsq(jacobian(x), equations(x, target), rcond=None)[0]
    feasible = np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    if not (result.success and np.max(np.abs(equations(x, target))) < 1e-12 and feasible):
        raise ValueError(
            "no tilted-hover trim within the tilt limits and rotor-speed bounds for the given rotation_d "
            f"({result.message})"
        )
    return x[:4], np.concatenate([x[4:] * w_h, np.zeros(4)])


# --------------------------------------------------------------------------------------------------------
# The env's physical command
# --------------------------------------------------------------------------------------------------------


def command_bounds(params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the env's physical command ``(ω̄_1..ω̄_4 [rad/s], α̇_1..α̇_4 [rad/s])``.

    Returns:
        ``(low, high)``, each shape ``(8,)``: speeds in ``[ω_min, ω_max]``, tilt rates in ``±tilt_rate_limit``.
    """
    low, high = _command_bounds(params)
    return low.copy(), high.copy()


@lru_cache(maxsize=64)
def _command_bounds(params: Params) -> tuple[np.ndarray, np.ndarray]:
    # Read-only and cached: command_to_inputs runs at every env step.
    low = np.concatenate([np.full(4, params.rotor_speed_min), np.full(4, -params.tilt_rate_limit)])
    high = np.concatenate([np.full(4, params.rotor_speed_max), np.full(4, params.tilt_rate_limit)])
    low.setflags(write=False)
    high.setflags(write=False)
    return low, high


def command_to_inputs(command: np.ndarray, params: Params) -> np.ndarray:
    """Model inputs for a physical command: ``w_i = σ_i·ω̄_i²``, tilt rates passed through.

    Both parts are first clipped to :func:`command_bounds` (the actuators saturate).

    Args:
        command: ``(ω̄_1..ω̄_4, α̇_1..α̇_4)``, shape ``(..., 8)``.
        params: Vehicle parameters.

    Returns:
        Inputs ``(w, w_α)``, shape ``(..., 8)``.
    """
    c = np.asarray(command, dtype=np.float64)
    if c.shape[-1:] != (INPUT_SIZE,):
        raise ValueError(f"command must have {INPUT_SIZE} entries in its last axis, got shape {c.shape}")
    inputs = np.empty(c.shape)
    _command_to_inputs_rows(np.ascontiguousarray(c).reshape(-1, INPUT_SIZE), params_vector(params),
                            inputs.reshape(-1, INPUT_SIZE))  # fmt: skip
    return inputs


@row_kernel
def _command_to_inputs_row(command: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    for j in range(INPUT_SIZE):
        c = command[j]
        if c < p[_CMD_LOW + j]:  # as np.clip: NaN passes through
            c = p[_CMD_LOW + j]
        elif c > p[_CMD_HIGH + j]:
            c = p[_CMD_HIGH + j]
        out[j] = _SPINS[j] * c**2 if j < 4 else c


@row_kernel
def _command_to_inputs_rows(command: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    for i in range(command.shape[0]):
        _command_to_inputs_row(command[i], p, out[i])


def inputs_to_command(inputs: np.ndarray, params: Params) -> np.ndarray:
    """Physical command for model inputs: ``ω̄_i = √max(σ_i·w_i, 0)`` (a wrong-way spin maps to 0).

    Args:
        inputs: ``(w, w_α)``, shape ``(..., 8)``.
        params: Vehicle parameters (unused: the map has no parameters; kept for the common interface).

    Returns:
        Command ``(ω̄, α̇)``, shape ``(..., 8)``; not clipped.
    """
    u = np.asarray(inputs, dtype=float)
    speeds = np.sqrt(np.maximum(SPIN_DIRECTIONS * u[..., :4], 0.0))
    return np.concatenate([speeds, u[..., 4:]], axis=-1)

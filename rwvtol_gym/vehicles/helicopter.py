"""Single-main-rotor helicopter with a tail rotor (report §3.2, §4.2; docs/physics.md §1), in the z-up frame.

Frames. The report writes the model in an inertial NED frame with a body frame x forward, y right, z down
(FRD). This module re-expresses it ONCE in the project's frames: world z up, body x forward, y left, z up
(FLU). With ``P = diag(1, -1, -1)`` (a rotation by π about x, so ``P = Pᵀ = P⁻¹``)::

    x_zup = P x_ned,   v_flu = P v_frd,   ω_flu = P ω_frd,   τ_flu = P τ_frd,   R_zup = P R_ned P.

The equivalence with the report's NED equations is proven numerically in ``tests/test_helicopter.py``.

State (``STATE_SIZE = 18``), batch-first ``(..., 18)``:

    ======  =====================================  ==========
    Index   Quantity                               Frame
    ======  =====================================  ==========
    0:3     position x (m)                         world
    3:6     velocity v (m/s)                       body (FLU)
    6:15    R, body → world, row-major             —
    15:18   body rates ω (rad/s)                   body (FLU)
    ======  =====================================  ==========

Inputs (``INPUT_SIZE = 4``): ``(T, a, b, T_t)`` = main-rotor thrust (N, along +z_B when a = b = 0),
longitudinal and lateral flapping of the tip-path plane (rad, small), tail-rotor thrust (N; positive pushes
the tail to the left, the report's ``f_t = (0, -T_t, 0)`` in FRD).

Equations (report §3.2 with Ṙ corrected, docs/physics.md §0 finding 1)::

    ẋ = R v;   m v̇ = −m ω×v + F_B;   Ṙ = R S(ω);   J ω̇ = −ω×Jω + τ_B.

Body wrench, computed from the inputs and the per-rotor geometry (not from the report's lumped ``Σ_R``,
``Σ_T``, which hold only for ``h_m = h_t``):

- main rotor: ``f_M = T·(−a, b, −1)`` FRD, i.e. ``T·(−a, −b, 1)`` FLU, acting at the hub ``r_M``;
- tail rotor: ``f_t = (0, −T_t, 0)`` FRD, i.e. ``(0, T_t, 0)`` FLU, acting at ``r_t``;
- momentum drag (report §4.2): ``−Q v`` acting at ``r_Q = (0, 0, drag_height)``. Its moment
  ``r_Q × (−Q v)`` is the report's ``−ε_m Q S(e3) v`` (NED) with ``ε_m = −drag_height``: a drag acting at
  the hub gives ``ε_m = h_m`` [derived];
- main-rotor reaction torque (optional, ``reaction_torque``; absent from the report): ``−s·Q_M(T)·e3``
  about the shaft, ``s = rotor_spin`` (+1: rotor turns anticlockwise seen from above);
- gravity ``−m g Rᵀ e3``.

Reaction-torque model. The shaft torque equals the rotor power over its speed, ``Q_M = P/Ω``, with hover
momentum theory for the induced power and the blade-element profile power (Leishman, *Principles of
Helicopter Aerodynamics*, 2nd ed., chs. 2–3; the same ``C_Q = C_T^{3/2}/√2 + σ C_D0/8`` appears in
Gavrilets' X-Cell model at μ = 0)::

    Q_M(T) = ( T^{3/2} / √(2 ρ A)  +  ρ A (Ω R)^3 σ C_D0 / 8 ) / Ω,   A = π R².

For the X-Cell 60 at hover this is ≈ 6.24 N·m, cancelled by ≈ 6.85 N of tail thrust.

Momentum drag. ``Q = ρ A v_i`` with the hover induced velocity ``v_i = √(T/(2ρA))`` gives
``Q = √(ρ A T / 2)`` [derived]; ``momentum_drag=None`` evaluates it at ``T = m g`` (9.56 kg/s for the
X-Cell, docs/physics.md §4). The report's preset uses the author's ``Q = 0.1·√(m g)``.

Presets and sources:

- ``report``: the author's parameter file ``helicopter_params_LINEARIZED.m`` (GitHub zlingBryan/GIT_RWVTOLs):
  m 4.5 kg, ``h = L = 0.001`` m, ``J = 1e−3 I₃``, ``Q = 0.1√(mg)``, ``ε_m = 0.01``. The file gives no rotor
  positions along x (its linear model takes Γ directly). We take ``l_m = 0`` (hub above the CoM: the report's
  linear model has no ``T·Σ_T`` pitching moment, which ``l_m ≠ 0`` would add) and ``l_t = −0.75`` m (the
  X-Cell's 0.91 m scaled by ``(4.5/8.2)^{1/3}``, mass to length). ``h`` keeps the author's NED sign,
  ``h_m = h_t = +0.001`` (hub 1 mm *below* the CoM): that is the sign for which ``place`` reproduces the
  report's K1, K2 (docs/physics.md §1). Reaction torque off, so the hover tail thrust is zero.
- ``xcell60``: Miniature Aircraft X-Cell 60 SE (V. Gavrilets, "Dynamic model for a miniature aerobatic
  helicopter", Handbook of UAVs, Springer 2015, via a public model of it): m 8.2 kg,
  ``J = diag(0.18, 0.34, 0.28)``, hub 0.235 m above the CoM, tail rotor 0.91 m aft and 0.08 m above,
  Ω 167 rad/s, R 0.775 m, two blades of chord 0.058 m (σ = 2c/(πR) = 0.0476), C_D0 0.024, ρ 1.204 kg/m³;
  the main rotor turns clockwise seen from above (``rotor_spin = −1``) as in that model (its reaction torque
  is ``−Q_e`` about NED z), so the hover tail thrust is positive. Momentum drag at the hub
  (``drag_height = 0.235``). The chord/C_D0/spin are [unverified] against the printed handbook.
- Both: flapping limited to ±0.2 rad (≈ 11.5°: still inside the small-angle model ``a, b ≪ 1``, and above the
  0.112 rad peak of the X-Cell closed loop from the report's initial condition); tail thrust limited to about a
  quarter of the weight (≈ 3× the X-Cell's hover anti-torque thrust).

Hover trim (exact): with ``v = ω = 0`` the moments vanish for
``a = −x_m/z_m``, ``T_t = s·Q_M(T)/(x_t − x_m z_t/z_m)``, ``bT = (z_t T_t − y_m T)/z_m`` (FLU positions), and
the rotor force ``(−aT, −bT + T_t, T)`` must equal ``m g Rᵀe3``; its norm fixes ``T`` (one scalar root) and
its direction the trim roll and pitch. With the tail rotor above the CoM but below the hub (X-Cell) the
tail's side force is not cancelled by the lateral flapping that balances its roll moment, so the X-Cell
hovers rolled by ≈ 0.056 rad (3.2°); the ``report`` preset hovers level with ``T = m g`` and zero flapping
and tail thrust.

Linearised model (report §4.2 corrected, docs/physics.md §1) in the z-up frame, see :func:`linear_model`.

Implementation. The equations above are written once, in numba-compiled kernels over one state row
(``_body_wrench``, ``_derivative_row``); :func:`derivative`, :func:`body_wrench`, :func:`rotor_torque` and
:func:`integrate_rows` (compiled RK4 with :func:`project`, the envs' hot path) are thin batch-first wrappers over
compiled loops across rows. An optional external wrench (world force ``f``, body torque) adds ``Rᵀf`` to
``F_B`` and the torque to ``τ_B``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numba import njit, prange
from scipy.optimize import brentq

from rwvtol_gym.integrators import (
    RK4_WORK_ROWS,
    as_rows,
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
from rwvtol_gym.spatial import euler_zyx_to_rot
from rwvtol_gym.vehicles._compiled import concatenate_blocks, project_rotation
from rwvtol_gym.vehicles._compiled import kinematics as _kinematics

STATE_SIZE = 18
INPUT_SIZE = 4
INPUT_NAMES = ("main_rotor_thrust", "longitudinal_flapping", "lateral_flapping", "tail_rotor_thrust")

#: ``P``: NED world ↔ z-up world and FRD body ↔ FLU body (its own inverse).
NED_TO_ZUP = np.diag([1.0, -1.0, -1.0])

#: State names of each decoupled channel of :func:`linear_model` (z-up frame, world velocities, ZYX Euler).
LINEAR_CHANNELS: dict[str, tuple[str, ...]] = {
    "longitudinal": ("x", "v_x", "theta", "omega_2"),
    "lateral": ("y", "v_y", "phi", "omega_1"),
    "altitude": ("z", "v_z"),
    "yaw": ("psi", "omega_3"),
}

#: Input of each channel: the mixer torque Γ_i (N·m, FLU) or the thrust deviation ``T − T_trim`` (N).
LINEAR_INPUTS: dict[str, str] = {
    "longitudinal": "Gamma_2",
    "lateral": "Gamma_1",
    "altitude": "delta_T",
    "yaw": "Gamma_3",
}

#: Sign of each channel's states and input, z-up = sign · NED (from ``P``: y, z, v_y, v_z flip; ZYX angles
#: map as (φ, θ, ψ) → (φ, −θ, −ψ); rates and torques as ``P``; the thrust is a scalar).
NED_CHANNEL_SIGNS: dict[str, tuple[tuple[float, ...], float]] = {
    "longitudinal": ((1.0, 1.0, -1.0, -1.0), -1.0),
    "lateral": ((-1.0, -1.0, 1.0, 1.0), 1.0),
    "altitude": ((-1.0, -1.0), 1.0),
    "yaw": ((-1.0, -1.0), -1.0),
}


@dataclass(frozen=True)
class Params:
    """Helicopter parameters; positions are in the body frame FLU (x forward, y left, z up) from the CoM.

    The report's symbols (NED/FRD signs) are properties: ``l_m, y_m, h_m, l_t, y_t, h_t, epsilon_m``.
    """

    mass: float  # m (kg)
    inertia_xx: float  # J_xx, roll (kg·m²)
    inertia_yy: float  # J_yy, pitch (kg·m²)
    inertia_zz: float  # J_zz, yaw (kg·m²)
    main_rotor_x: float  # hub forward of the CoM (m); report l_m
    main_rotor_y: float  # hub left of the CoM (m); report −y_m
    main_rotor_z: float  # hub above the CoM (m); report −h_m
    tail_rotor_x: float  # tail hub forward of the CoM (m), negative aft; report l_t
    tail_rotor_y: float  # tail hub left of the CoM (m); report −y_t
    tail_rotor_z: float  # tail hub above the CoM (m); report −h_t
    momentum_drag: float | None  # Q (kg/s); None: momentum theory √(ρ A m g / 2)
    drag_height: float  # height above the CoM where the momentum drag acts (m); report ε_m = −drag_height
    reaction_torque: bool  # include the main-rotor reaction (yaw) torque Q_M(T)
    rotor_spin: int = -1  # +1: main rotor anticlockwise seen from above, −1: clockwise (X-Cell)
    rotor_speed: float = 167.0  # Ω, main rotor (rad/s)
    rotor_radius: float = 0.775  # R_mr (m)
    blade_solidity: float = 0.0476  # σ = N_b c / (π R) (–)
    profile_drag_coefficient: float = 0.024  # C_D0 of the blade section (–)
    air_density: float = 1.204  # ρ (kg/m³)
    tail_thrust_max: float = 20.0  # |T_t| limit of the command (N)
    flapping_max: float = 0.2  # |a|, |b| limit of the command (rad)
    g: float = 9.81  # gravity (m/s²)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "reaction_torque":
                if not isinstance(value, (bool, np.bool_)):
                    raise ValueError(f"reaction_torque must be a bool, got {value!r}")
                continue
            if f.name == "momentum_drag" and value is None:
                continue
            real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            if not real or not math.isfinite(value):
                raise ValueError(f"{f.name} must be a finite number, got {value!r}")
        _require(self.mass > 0.0, "mass", self.mass, "> 0")
        for name in ("inertia_xx", "inertia_yy", "inertia_zz"):
            _require(getattr(self, name) > 0.0, name, getattr(self, name), "> 0")
        # A rigid body's principal moments satisfy the triangle inequality.
        Jx, Jy, Jz = self.inertia_xx, self.inertia_yy, self.inertia_zz
        for name, lhs, rhs in (("inertia_xx", Jx, Jy + Jz), ("inertia_yy", Jy, Jx + Jz), ("inertia_zz", Jz, Jx + Jy)):
            _require(lhs <= rhs * (1.0 + 1e-12), name, lhs, f"<= sum of the other two moments ({rhs})")
        if self.momentum_drag is not None:
            _require(self.momentum_drag >= 0.0, "momentum_drag", self.momentum_drag, ">= 0 or None")
        _require(self.rotor_spin in (-1, 1), "rotor_spin", self.rotor_spin, "in {-1, +1}")
        _require(self.rotor_speed > 0.0, "rotor_speed", self.rotor_speed, "> 0")
        _require(self.rotor_radius > 0.0, "rotor_radius", self.rotor_radius, "> 0")
        _require(0.0 < self.blade_solidity <= 1.0, "blade_solidity", self.blade_solidity, "in (0, 1]")
        _require(self.profile_drag_coefficient >= 0.0, "profile_drag_coefficient",
                 self.profile_drag_coefficient, ">= 0")  # fmt: skip
        _require(self.air_density > 0.0, "air_density", self.air_density, "> 0")
        _require(self.tail_thrust_max > 0.0, "tail_thrust_max", self.tail_thrust_max, "> 0")
        _require(0.0 < self.flapping_max <= 0.5, "flapping_max", self.flapping_max, "in (0, 0.5] rad")
        _require(self.g >= 0.0, "g", self.g, ">= 0")

    # ----- derived values -----
    @property
    def weight(self) -> float:
        """m g (N)."""
        return self.mass * self.g

    @property
    def J(self) -> np.ndarray:
        """Inertia matrix diag(J_xx, J_yy, J_zz) (kg·m²)."""
        return np.diag([self.inertia_xx, self.inertia_yy, self.inertia_zz])

    @property
    def disc_area(self) -> float:
        """Main-rotor disc area A = π R² (m²)."""
        return math.pi * self.rotor_radius**2

    @property
    def Q(self) -> float:
        """Momentum-drag coefficient Q (kg/s): the field, or momentum theory √(ρ A m g / 2) if it is None."""
        if self.momentum_drag is not None:
            return float(self.momentum_drag)
        return math.sqrt(self.air_density * self.disc_area * self.weight / 2.0)

    @property
    def r_main(self) -> np.ndarray:
        """Main-rotor hub, FLU (m)."""
        return np.array([self.main_rotor_x, self.main_rotor_y, self.main_rotor_z])

    @property
    def r_tail(self) -> np.ndarray:
        """Tail-rotor hub, FLU (m)."""
        return np.array([self.tail_rotor_x, self.tail_rotor_y, self.tail_rotor_z])

    @property
    def r_drag(self) -> np.ndarray:
        """Point where the momentum drag acts, FLU (m)."""
        return np.array([0.0, 0.0, self.drag_height])

    # The report's symbols, FRD body frame (z down): h < 0 means above the CoM, l_t < 0 behind it.
    @property
    def l_m(self) -> float:
        """Report l_m (m)."""
        return self.main_rotor_x

    @property
    def y_m(self) -> float:
        """Report y_m (m, FRD: right)."""
        return -self.main_rotor_y

    @property
    def h_m(self) -> float:
        """Report h_m (m, FRD: down)."""
        return -self.main_rotor_z

    @property
    def l_t(self) -> float:
        """Report l_t (m)."""
        return self.tail_rotor_x

    @property
    def y_t(self) -> float:
        """Report y_t (m, FRD: right)."""
        return -self.tail_rotor_y

    @property
    def h_t(self) -> float:
        """Report h_t (m, FRD: down)."""
        return -self.tail_rotor_z

    @property
    def epsilon_m(self) -> float:
        """Report ε_m (m) of the moment ``−ε_m Q S(e3) v`` (NED); equals h_m for drag at the hub."""
        return -self.drag_height


def _require(ok: bool, name: str, value: object, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")


_REPORT_MASS = 4.5
_REPORT_G = 9.81
_XCELL_MASS = 8.2

PRESETS: dict[str, Params] = {
    "report": Params(
        mass=_REPORT_MASS,
        inertia_xx=1e-3,
        inertia_yy=1e-3,
        inertia_zz=1e-3,
        main_rotor_x=0.0,
        main_rotor_y=0.0,
        main_rotor_z=-0.001,  # author's h = +0.001 (NED)
        tail_rotor_x=-0.75,  # not in the author's file: see the module docstring
        tail_rotor_y=0.0,
        tail_rotor_z=-0.001,  # h_t = h_m = h
        momentum_drag=0.1 * math.sqrt(_REPORT_MASS * _REPORT_G),  # author's ke5·√(m g), ke5 = 0.1
        drag_height=-0.01,  # author's ε_m = 0.01 (NED)
        reaction_torque=False,
        tail_thrust_max=0.25 * _REPORT_MASS * _REPORT_G,
        g=_REPORT_G,
    ),
    "xcell60": Params(
        mass=_XCELL_MASS,
        inertia_xx=0.18,
        inertia_yy=0.34,
        inertia_zz=0.28,
        main_rotor_x=0.0,
        main_rotor_y=0.0,
        main_rotor_z=0.235,
        tail_rotor_x=-0.91,
        tail_rotor_y=0.0,
        tail_rotor_z=0.08,
        momentum_drag=None,  # √(ρ A m g / 2) ≈ 9.56 kg/s
        drag_height=0.235,  # momentum drag at the hub: ε_m = h_m
        reaction_torque=True,
        rotor_spin=-1,
        rotor_speed=167.0,
        rotor_radius=0.775,
        blade_solidity=2 * 0.058 / (math.pi * 0.775),
        profile_drag_coefficient=0.024,
        air_density=1.204,
        tail_thrust_max=20.0,
        g=9.81,
    ),
}


def get_params(name_or_params: str | Params) -> Params:
    """A preset by name, or ``Params`` passed through.

    Raises:
        ValueError: For an unknown preset name (the message lists the names).
    """
    if isinstance(name_or_params, Params):
        return name_or_params
    if name_or_params not in PRESETS:
        raise ValueError(f"unknown helicopter preset {name_or_params!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name_or_params]


# ----- state access -----
def position(state: np.ndarray) -> np.ndarray:
    """World position (m), shape ``(..., 3)``."""
    return np.asarray(state)[..., 0:3]


def rotation(state: np.ndarray) -> np.ndarray:
    """Body-to-world rotation R, shape ``(..., 3, 3)``."""
    s = np.asarray(state)
    return s[..., 6:15].reshape(s.shape[:-1] + (3, 3))


def body_velocity(state: np.ndarray) -> np.ndarray:
    """Velocity in the body frame FLU (m/s), shape ``(..., 3)`` (the integrated state)."""
    return np.asarray(state)[..., 3:6]


def velocity(state: np.ndarray) -> np.ndarray:
    """World velocity ẋ = R v (m/s), shape ``(..., 3)``."""
    return kinematics(state)[..., 3:6]


def kinematics(state: np.ndarray) -> np.ndarray:
    """World position, world velocity ``R v``, R (row-major) and body rates in one array, ``(..., 18)``."""
    return _kinematics(_kinematics_rows, state)


def body_rates(state: np.ndarray) -> np.ndarray:
    """Body rates ω (rad/s, FLU), shape ``(..., 3)``."""
    return np.asarray(state)[..., 15:18]


def make_state(
    position: np.ndarray,
    velocity: np.ndarray,
    rotation: np.ndarray,
    body_rates: np.ndarray,
    params: Params | None = None,
    **extras: Any,
) -> np.ndarray:
    """Pack a state from world position, WORLD velocity, R and body rates (batch-first, broadcast).

    Args:
        position: World position (m), ``(..., 3)``.
        velocity: World velocity (m/s), ``(..., 3)``; stored as body velocity ``Rᵀ ẋ``.
        rotation: Body-to-world R, ``(..., 3, 3)``.
        body_rates: ω (rad/s), ``(..., 3)``.
        params: Unused (kept for the common vehicle interface).
        **extras: None accepted: the helicopter state has no extra blocks.

    Returns:
        States, ``(..., 18)``.

    Raises:
        ValueError: For any extra block.
    """
    if extras:
        raise ValueError(f"the helicopter state has no extra blocks, got {sorted(extras)}")
    p = np.asarray(position, dtype=float)
    vw = np.asarray(velocity, dtype=float)
    R = np.asarray(rotation, dtype=float)
    w = np.asarray(body_rates, dtype=float)
    batch = np.broadcast_shapes(p.shape[:-1], vw.shape[:-1], R.shape[:-2], w.shape[:-1])
    R = np.broadcast_to(R, batch + (3, 3))
    vb = np.einsum("...ji,...j->...i", R, np.broadcast_to(vw, batch + (3,)))
    return concatenate_blocks([p, vb, R.reshape(batch + (9,)), w])


def project(state: np.ndarray) -> np.ndarray:
    """Re-orthonormalise R (nearest rotation: SVD with the determinant fix, report §3.2.2); rest unchanged.

    Computed by the compiled :func:`~rwvtol_gym.vehicles._compiled.project_rotation` (the same matrix as
    :func:`rwvtol_gym.spatial.project_to_so3`, by Newton–Schulz iteration near SO(3)), row by row.
    """
    s = np.array(state, dtype=float, copy=True)
    rows = np.ascontiguousarray(s.reshape(-1, STATE_SIZE))
    _project_rows(rows)
    return rows.reshape(s.shape)


# ----- compiled model -----
# The equations live once, in the per-row kernels below (numba); the public batch-first functions are thin
# wrappers over compiled row loops. Parameters reach the kernels as one packed float64 vector.
(_M, _JX, _JY, _JZ, _XM, _YM, _ZM, _XT, _ZT, _QD, _DH, _W, _REACT, _SPIN, _OMEGA, _RADIUS, _RHO, _AREA, _SIGMA,
 _CD0, _INDUCED_DENOMINATOR, _PROFILE_POWER) = range(22)  # fmt: skip
_PVEC_SIZE = 22


@functools.lru_cache(maxsize=64)
def params_vector(params: Params) -> np.ndarray:
    """The parameters as the kernels read them: a read-only float64 vector (cached per ``Params``)."""
    p = params
    values = (p.mass, p.inertia_xx, p.inertia_yy, p.inertia_zz, p.main_rotor_x, p.main_rotor_y, p.main_rotor_z,
              p.tail_rotor_x, p.tail_rotor_z, p.Q, p.drag_height, p.weight, float(bool(p.reaction_torque)),
              float(p.rotor_spin), p.rotor_speed, p.rotor_radius, p.air_density, p.disc_area, p.blade_solidity,
              p.profile_drag_coefficient)  # fmt: skip
    # The rotor torque's constant parts, evaluated once here in the kernel's order of operations (the same
    # numbers bit for bit) instead of at every derivative evaluation: √(2ρA) and ρA(ΩR)³σC_D0/8.
    rho, area, tip_speed = p.air_density, p.disc_area, p.rotor_speed * p.rotor_radius
    sigma, cd0 = p.blade_solidity, p.profile_drag_coefficient
    profile_power = rho * area * (tip_speed * tip_speed * tip_speed) * sigma * cd0 / 8.0
    values += (math.sqrt(2.0 * rho * area), profile_power)
    vec = np.array(values, dtype=np.float64)
    vec.setflags(write=False)
    return vec


@row_kernel
def _rotor_torque(thrust: float, p: np.ndarray) -> float:
    # Q_M(T) = (|T|^{3/2}/√(2ρA) + ρA(ΩR)³σC_D0/8)/Ω, see the module docstring.
    T = abs(thrust)
    # T·√T rather than pow(): the same numbers to rounding, several times faster. √(2ρA) and the profile power
    # ρA(ΩR)³σC_D0/8 are constants of the parameter vector (see params_vector).
    induced_power = T * math.sqrt(T) / p[_INDUCED_DENOMINATOR]
    return (induced_power + p[_PROFILE_POWER]) / p[_OMEGA]


@row_kernel
def _reaction_yaw_torque(thrust: float, p: np.ndarray) -> float:
    # −s·Q_M(T) about body z, or nothing when the reaction torque is switched off.
    if p[_REACT] == 0.0:
        return 0.0
    return -p[_SPIN] * _rotor_torque(thrust, p)


@row_kernel
def _body_wrench(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Body force and moment about the CoM, FLU, of state row ``x`` and inputs ``u = (T, a, b, T_t)``."""
    T, a, b, T_t = u[0], u[1], u[2], u[3]
    # Main rotor: the report's f_M = T(−a, b, −1) in FRD is T(−a, −b, 1) in FLU; tail f_t = (0, T_t, 0).
    fx, fy = -a * T, -b * T
    # Momentum drag −Q v acting at r_Q = (0, 0, drag_height).
    Q = p[_QD]
    dx, dy, dz = -Q * x[3], -Q * x[4], -Q * x[5]
    # Gravity −m g Rᵀe3: Rᵀe3 is R's third row (world up seen in the body), entries 12:15 of the state.
    W = p[_W]
    Fx = fx + dx - W * x[12]
    Fy = fy + T_t + dy - W * x[13]
    Fz = T + dz - W * x[14]
    xm, ym, zm = p[_XM], p[_YM], p[_ZM]
    xt, zt = p[_XT], p[_ZT]
    d = p[_DH]
    # r_M × f_M + r_t × f_t + r_Q × f_drag (r_t × f_t = (−z_t T_t, 0, x_t T_t); r_Q = (0, 0, d)).
    tx = ym * T - zm * fy - zt * T_t - d * dy
    ty = zm * fx - xm * T + d * dx
    tz = xm * fy - ym * fx + xt * T_t + _reaction_yaw_torque(T, p)
    return Fx, Fy, Fz, tx, ty, tz


@row_kernel
def _derivative_row(x: np.ndarray, u: np.ndarray, e: np.ndarray, has_e: bool, p: np.ndarray, out: np.ndarray) -> None:
    """``ẋ`` of one state row into ``out``; ``e`` = (world force, body torque) added when ``has_e``."""
    Fx, Fy, Fz, tx, ty, tz = _body_wrench(x, u, p)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = x[6], x[7], x[8], x[9], x[10], x[11], x[12], x[13], x[14]
    if has_e:
        # A world force enters the body-frame momentum equation as Rᵀ f.
        Fx += r00 * e[0] + r10 * e[1] + r20 * e[2]
        Fy += r01 * e[0] + r11 * e[1] + r21 * e[2]
        Fz += r02 * e[0] + r12 * e[1] + r22 * e[2]
        tx += e[3]
        ty += e[4]
        tz += e[5]
    vx, vy, vz = x[3], x[4], x[5]
    wx, wy, wz = x[15], x[16], x[17]
    m = p[_M]
    Jx, Jy, Jz = p[_JX], p[_JY], p[_JZ]
    # ẋ = R v.
    out[0] = r00 * vx + r01 * vy + r02 * vz
    out[1] = r10 * vx + r11 * vy + r12 * vz
    out[2] = r20 * vx + r21 * vy + r22 * vz
    # m v̇ = −m ω×v + F_B.
    out[3] = wz * vy - wy * vz + Fx / m
    out[4] = wx * vz - wz * vx + Fy / m
    out[5] = wy * vx - wx * vy + Fz / m
    # Ṙ = R S(ω), row by row: (R S(ω))_i = (R_i1 ωz − R_i2 ωy, R_i2 ωx − R_i0 ωz, R_i0 ωy − R_i1 ωx).
    for i in range(3):
        r0, r1, r2 = x[6 + 3 * i], x[7 + 3 * i], x[8 + 3 * i]
        out[6 + 3 * i] = r1 * wz - r2 * wy
        out[7 + 3 * i] = r2 * wx - r0 * wz
        out[8 + 3 * i] = r0 * wy - r1 * wx
    # J ω̇ = −ω×Jω + τ_B (J diagonal).
    out[15] = (tx - (Jz - Jy) * wy * wz) / Jx
    out[16] = (ty - (Jx - Jz) * wz * wx) / Jy
    out[17] = (tz - (Jy - Jx) * wx * wy) / Jz


@row_kernel
def _kinematics_row(x: np.ndarray, out: np.ndarray) -> None:
    for j in range(3):
        out[j] = x[j]
        # ẋ = R v, row j of R times the body velocity.
        out[3 + j] = x[6 + 3 * j] * x[3] + x[7 + 3 * j] * x[4] + x[8 + 3 * j] * x[5]
        out[15 + j] = x[15 + j]
    for j in range(9):
        out[6 + j] = x[6 + j]


@row_kernel
def _kinematics_rows(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        _kinematics_row(x[i], out[i])


@row_kernel
def _command_to_inputs_row(command: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    # The command is the inputs (see command_to_inputs).
    for j in range(INPUT_SIZE):
        out[j] = command[j]


@row_kernel
def _control_row(x, command, pc, p, dt, n_steps, work, kin):
    # One control period of one row for the env's fused step (rwvtol_gym.envs.core._control_steps): the command
    # mapped with the nominal vector pc, the physics on the row's own p.
    return control_row(_derivative_row, _project_row, _command_to_inputs_row, _kinematics_row, x, command, pc, p, dt,
                       n_steps, work, kin)  # fmt: skip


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


@row_kernel
def _body_wrench_rows(x: np.ndarray, u: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        f = _body_wrench(x[i] if x.shape[0] > 1 else x[0], u[i] if u.shape[0] > 1 else u[0], p)
        for j in range(6):
            out[i, j] = f[j]


@row_kernel
def _rotor_torque_map(thrust: np.ndarray, p: np.ndarray, reaction: bool, out: np.ndarray) -> None:
    for i in range(thrust.shape[0]):
        out[i] = _reaction_yaw_torque(thrust[i], p) if reaction else _rotor_torque(thrust[i], p)


# ----- forces and moments -----
def rotor_torque(thrust: np.ndarray, params: Params) -> np.ndarray:
    """Main-rotor shaft torque magnitude ``Q_M(T) = P/Ω`` (N·m): momentum-theory induced plus profile power.

    Args:
        thrust: Main-rotor thrust T (N), any shape; the induced term uses ``|T|``.
        params: Helicopter parameters.

    Returns:
        ``Q_M`` (N·m), same shape, ``>= 0``.
    """
    T = np.asarray(thrust, dtype=np.float64)
    out = np.empty(T.shape)
    _rotor_torque_map(np.ascontiguousarray(T).reshape(-1), params_vector(params), False, out.reshape(-1))
    return out


def reaction_yaw_torque(thrust: np.ndarray, params: Params) -> np.ndarray:
    """Reaction torque on the fuselage about body z (N·m, FLU): ``−s Q_M(T)``, zero when it is switched off."""
    T = np.asarray(thrust, dtype=np.float64)
    out = np.empty(T.shape)
    _rotor_torque_map(np.ascontiguousarray(T).reshape(-1), params_vector(params), True, out.reshape(-1))
    return out


def body_wrench(state: np.ndarray, inputs: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Body force F_B (N) and moment τ_B (N·m) about the CoM, both FLU, shape ``(..., 3)`` each.

    The sum of the rotors' forces, the momentum drag and gravity, and of their moments ``r × f`` plus the
    reaction torque (see the module docstring); the compiled kernel that :func:`derivative` uses.

    Args:
        state: States ``(..., 18)``.
        inputs: ``(T, a, b, T_t)``, shape ``(..., 4)``; broadcast against the state's batch.
        params: Helicopter parameters.
    """
    batch = np.broadcast_shapes(np.shape(state)[:-1], np.shape(inputs)[:-1])
    x = as_rows(state, STATE_SIZE, batch, "state")
    u = as_rows(inputs, INPUT_SIZE, batch, "inputs")
    out = np.empty((math.prod(batch), 6))
    _body_wrench_rows(x, u, params_vector(params), out)
    out = out.reshape(batch + (6,))
    return out[..., :3], out[..., 3:]


def derivative(state: np.ndarray, inputs: np.ndarray, params: Params, external: np.ndarray | None = None) -> np.ndarray:
    """``ẋ = R v``, ``m v̇ = −m ω×v + F_B``, ``Ṙ = R S(ω)``, ``J ω̇ = −ω×Jω + τ_B`` (batch-first, pure).

    Args:
        state: States ``(..., 18)``.
        inputs: ``(T, a, b, T_t)``, ``(..., 4)``; broadcast against the state's batch.
        params: Helicopter parameters.
        external: Optional external wrench ``(..., 6)``: a force in the WORLD frame (N) and a torque in the
            BODY frame (N·m) about the CoM, added to ``F_B`` (as ``Rᵀ f``) and ``τ_B``; ``None`` for none.

    Returns:
        State derivatives, ``(..., 18)``.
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
        state: States ``(N, 18)`` or ``(18,)``.
        inputs: Inputs ``(N, 4)`` or ``(4,)``.
        params: Helicopter parameters, or per-row parameter vectors ``(N, P)`` (rows of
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


# ----- hover trim -----
@functools.lru_cache(maxsize=64)
def _trim(params: Params) -> tuple[float, float, float, float, float, float]:
    """Exact hover trim ``(T, a, b, T_t, φ, θ)`` (see the module docstring for the derivation)."""
    x_m, y_m, z_m = params.main_rotor_x, params.main_rotor_y, params.main_rotor_z
    x_t, z_t = params.tail_rotor_x, params.tail_rotor_z
    W = params.weight
    if W == 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if z_m == 0.0:
        raise ValueError("hover trim needs main_rotor_z (report −h_m) != 0: the flapping has no moment arm")
    a = -x_m / z_m + 0.0  # + 0.0: no signed zero in the trim
    arm = x_t - x_m * z_t / z_m
    if params.reaction_torque and arm == 0.0:
        raise ValueError("hover trim needs tail_rotor_x - main_rotor_x·tail_rotor_z/main_rotor_z != 0")

    def tail(T: float) -> float:
        return float(-reaction_yaw_torque(T, params)) / arm if params.reaction_torque else 0.0

    def lateral(T: float) -> float:
        # T_t − bT: the side force the rotors leave for gravity to balance.
        T_t = tail(T)
        return T_t - (z_t * T_t - y_m * T) / z_m

    def residual(T: float) -> float:
        return T * T * (1.0 + a * a) + lateral(T) ** 2 - W * W

    # residual(0) = lateral(0)² − W² < 0 for any sensible airframe; residual(W) >= 0.
    T = W if residual(W) == 0.0 else brentq(residual, 0.0, W, xtol=1e-15 * W, maxiter=200)
    T_t = tail(T)
    b = (z_t * T_t - y_m * T) / (z_m * T)
    side = lateral(T)
    # Rotor force (−aT, side, T) = m g Rᵀe3 = W(−sin θ, cos θ sin φ, cos θ cos φ).
    theta = math.asin(max(-1.0, min(1.0, a * T / W)))
    phi = math.atan2(side, T)
    return (float(T), float(a), float(b), float(T_t), float(phi), float(theta))


def hover_rotation(params: Params) -> np.ndarray:
    """Trim attitude ``Rz(0) Ry(θ*) Rx(φ*)`` (level for the report preset), shape ``(3, 3)``."""
    _, _, _, _, phi, theta = _trim(params)
    return euler_zyx_to_rot(np.array([phi, theta, 0.0]))


def hover_state(params: Params, position: np.ndarray = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Hover equilibrium at ``position`` (``(..., 3)``): zero velocity and rates, trim attitude."""
    p = np.asarray(position, dtype=float)
    return make_state(p, np.zeros_like(p), hover_rotation(params), np.zeros_like(p))


def hover_inputs(params: Params) -> np.ndarray:
    """Trim inputs ``(T, a, b, T_t)``: ``derivative(hover_state, hover_inputs) == 0`` to rounding."""
    T, a, b, T_t, _, _ = _trim(params)
    return np.array([T, a, b, T_t])


# ----- mixer -----
def mixer_matrix(params: Params) -> np.ndarray:
    """The report's mixer ``Γ = M (bT, aT, T_t)``, written for FLU torques, shape ``(3, 3)``.

    With FLU hub positions (x_m, ·, z_m), (x_t, ·, z_t)::

        M = [[ z_m,   0, −z_t],
             [   0, −z_m,   0],
             [−x_m,   0,  x_t]]

    which is ``P·M_report`` with the report's ``M = [[−h, 0, h], [0, −h, 0], [l_m, 0, −l_t]]`` when
    ``h_m = h_t = h``. Γ is the moment the flapping and the tail thrust produce; the full ``τ_B`` adds the
    thrust-offset moment ``T·Σ_T``, the dropped ``y_m·aT`` term, the drag and the reaction torque.
    """
    z_m, x_m = params.main_rotor_z, params.main_rotor_x
    z_t, x_t = params.tail_rotor_z, params.tail_rotor_x
    return np.array([[z_m, 0.0, -z_t], [0.0, -z_m, 0.0], [-x_m, 0.0, x_t]])


def wrench_from_inputs(inputs: np.ndarray, params: Params) -> np.ndarray:
    """``(T, a, b, T_t) → (T, Γ1, Γ2, Γ3)`` with ``Γ = M (bT, aT, T_t)`` (FLU, N·m), batch-first."""
    u = np.asarray(inputs, dtype=float)
    T = u[..., 0]
    x = np.stack([u[..., 2] * T, u[..., 1] * T, u[..., 3]], axis=-1)
    gamma = np.einsum("ij,...j->...i", mixer_matrix(params), x)
    return np.concatenate([T[..., None], gamma], axis=-1)


def inputs_from_wrench(wrench: np.ndarray, params: Params) -> np.ndarray:
    """``(T, Γ1, Γ2, Γ3) → (T, a, b, T_t)``: ``(bT, aT, T_t) = M⁻¹ Γ``, then ``a = aT/T``, ``b = bT/T``.

    Raises:
        ValueError: If M is singular (``det M = −z_m (z_m x_t − z_t x_m)``, i.e. ``h²(l_m − l_t)`` for
            ``h_m = h_t = h``: zero hub height or ``l_m = l_t``) or if any thrust is ``<= 0``.
    """
    w = np.asarray(wrench, dtype=float)
    M = mixer_matrix(params)
    det = -params.main_rotor_z * (params.main_rotor_z * params.tail_rotor_x - params.tail_rotor_z * params.main_rotor_x)
    scale = max(np.max(np.abs(M)), 1e-300)
    if abs(det) <= 1e-12 * scale**3:
        raise ValueError(
            "mixer M is singular: needs main_rotor_z (h_m) != 0 and "
            "main_rotor_z·tail_rotor_x != tail_rotor_z·main_rotor_x (h²(l_m − l_t) != 0 for h_m = h_t)"
        )
    T = w[..., 0]
    if np.any(~(T > 0.0)):
        raise ValueError("main-rotor thrust T must be > 0 to recover the flapping a = aT/T, b = bT/T")
    x = np.einsum("ij,...j->...i", np.linalg.inv(M), w[..., 1:4])
    return np.stack([T, x[..., 1] / T, x[..., 0] / T, x[..., 2]], axis=-1)


# ----- linearised model -----
def linear_model(params: Params) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The report's decoupled near-hover model (§4.2, corrected: docs/physics.md §1) in the z-up frame.

    States per channel are in :data:`LINEAR_CHANNELS` (world position and velocity, small ZYX Euler angles
    with ``η̇ ≈ ω``), inputs in :data:`LINEAR_INPUTS`. With ``h = z_m`` (main hub above the CoM),
    ``d = drag_height``, ``Q`` the momentum drag::

        longitudinal  v̇_x = −(Q/m) v_x + g θ + Γ2/(m h);   ω̇2 = −(d Q/J_yy) v_x + Γ2/J_yy
        lateral       v̇_y = −(Q/m) v_y − g φ − Γ1/(m h);   ω̇1 = +(d Q/J_xx) v_y + Γ1/J_xx
        altitude      v̇_z = −(Q/m) v_z + (T − T_trim)/m
        yaw           ω̇3 = Γ3/J_zz

    This is the NED table of docs/physics.md under ``x_zup = S x_ned`` with the signs of
    :data:`NED_CHANNEL_SIGNS` (``A_zup = S A_ned S``, ``B_zup = s_u S B_ned``), using ``h_ned = −h`` and
    ``ε_m = −d``. It is the exact Jacobian of :func:`derivative` at hover when ``h_m = h_t``, ``l_m = y_m = 0``
    and the reaction torque is off (the ``report`` preset). For other airframes it neglects: the yaw-to-
    lateral coupling of the tail force when ``h_m ≠ h_t``, the ``T·Σ_T`` and ``y_m aT`` moments, the trim
    tilt and the reaction torque's dependence on T.

    Returns:
        ``{channel: (A, B)}`` with ``A`` square and ``B`` of shape ``(n, 1)``.
    """
    m, g, Q, h, d = params.mass, params.g, params.Q, params.main_rotor_z, params.drag_height
    Jx, Jy, Jz = params.inertia_xx, params.inertia_yy, params.inertia_zz
    if h == 0.0:
        raise ValueError("linear_model needs main_rotor_z (hub height, report −h) != 0")
    long_A = np.array([[0, 1, 0, 0], [0, -Q / m, g, 0], [0, 0, 0, 1], [0, -d * Q / Jy, 0, 0]], dtype=float)
    long_B = np.array([[0.0], [1.0 / (m * h)], [0.0], [1.0 / Jy]])
    lat_A = np.array([[0, 1, 0, 0], [0, -Q / m, -g, 0], [0, 0, 0, 1], [0, d * Q / Jx, 0, 0]], dtype=float)
    lat_B = np.array([[0.0], [-1.0 / (m * h)], [0.0], [1.0 / Jx]])
    alt_A = np.array([[0.0, 1.0], [0.0, -Q / m]])
    alt_B = np.array([[0.0], [1.0 / m]])
    yaw_A = np.array([[0.0, 1.0], [0.0, 0.0]])
    yaw_B = np.array([[0.0], [1.0 / Jz]])
    return {
        "longitudinal": (long_A, long_B),
        "lateral": (lat_A, lat_B),
        "altitude": (alt_A, alt_B),
        "yaw": (yaw_A, yaw_B),
    }


# ----- env command -----
def command_bounds(params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the physical command (= the inputs): ``T ∈ [0, 2mg]``, ``a, b ∈ ±flapping_max``,
    ``T_t ∈ ±tail_thrust_max``."""
    fm, tm = params.flapping_max, params.tail_thrust_max
    low = np.array([0.0, -fm, -fm, -tm])
    high = np.array([2.0 * params.weight, fm, fm, tm])
    return low, high


def command_to_inputs(command: np.ndarray, params: Params) -> np.ndarray:
    """The command is the inputs ``(T, a, b, T_t)`` (identity map), batch-first."""
    return np.array(command, dtype=float, copy=True)


def inputs_to_command(inputs: np.ndarray, params: Params) -> np.ndarray:
    """Inverse of :func:`command_to_inputs` (identity)."""
    return np.array(inputs, dtype=float, copy=True)

"""Hexacopter: six fixed-pitch rotors in three counter-rotating pairs (report §3.3; Alaimo et al. 2013).

Frames (docs/physics.md, Conventions): world z up (gravity −z); body x forward, y left, z up along the thrust.
The attitude is a unit quaternion ``q = (q0, q1, q2, q3)`` (Hamilton, scalar first, body → world) as in the
report; ``R(q)`` is the report's matrix ``Q`` and ``ν = (p, q, r)`` are body rates.

Geometry. Rotor ``i`` sits at ``l·(cos θ_i, sin θ_i, 0)`` in body axes and spins about ``+z_B`` with sign
``s_i`` (+1: counter-clockwise seen from above). The allocation (mixer) is DERIVED from this geometry, not
typed in: rotor i produces the force ``(0, 0, k ω_i²)`` at its hub, so ``r_i × f_i`` gives
``τ_x = Σ k l sin θ_i ω_i²`` and ``τ_y = −Σ k l cos θ_i ω_i²``; its reaction torque about ``z_B`` is
``−s_i (b ω_i² + I_r ω̇_i)`` (the motor drives the rotor against its drag and accelerates it; the body gets
the opposite torque). For the report's layout, ``θ_i = (i−1)·60°`` and ``s = (+1, −1, +1, −1, +1, −1)``,
this reproduces the corrected formulas of docs/physics.md §2 (the report's 3/4 and 1/4 coefficients are typos):

    τ_x = (√3/2)·k·l·(ω2² + ω3² − ω5² − ω6²)
    τ_y = k·l·(−ω1² − ½ω2² + ½ω3² + ω4² + ½ω5² − ½ω6²)
    τ_z = −Σ s_i·(b·ω_i² + I_r·ω̇_i)

Model (docs/physics.md §2)::

    T = k Σ ω_i²
    m ξ̈ = −m g e3 + R(q)·(0, 0, T)
    I ν̇ = −ν × Iν − Γ + τ,      Γ = I_r·ν × (0, 0, ω_Γ),   ω_Γ = Σ s_i ω_i
    q̇ = E(q)·ν                  (E = spatial.quat_rate_matrix; q renormalised by :func:`project`)
    ω̇_i = (ω_cmd,i − ω_i)/τ_m   (only with motor lag, ``motor_time_constant > 0``)

The gyroscopic term uses the same spin signs as the drag torque, so the total angular momentum
``H = R·(Iν + I_r ω_Γ e3)`` of body plus rotors is conserved when no aerodynamic torque acts (tested).
Without motor lag the rotor speeds are the inputs and jump at each control instant, so ``ω̇_i`` and the
``I_r ω̇_i`` term are zero between jumps (an impulse at a jump is not modelled, as in the report).
Thrust is ``k ω²`` for the inputs' range ``[0, ω_max]``; negative rotor speeds are outside the model.

Implementation. The equations above are written once, in a numba-compiled kernel over one state row
(``_derivative_row``, which reads the mixer of :func:`allocation_matrix` from :func:`params_vector`);
:func:`derivative` and :func:`integrate_rows` (compiled RK4 with :func:`project`, the envs' hot path) are thin
batch-first wrappers over compiled loops across rows. An optional external wrench (world force ``f``, body
torque) adds ``f`` to ``m ξ̈`` and the torque to ``I ν̇``.

State layout. Without motor lag ``STATE_SIZE = 13``; with motor lag the six actual rotor speeds are appended,
so the size depends on the parameters: use :func:`state_size(params) <state_size>`.

    ======  ==============================================  =========
    Index   Quantity                                        Unit
    ======  ==============================================  =========
    0:3     position ξ, world                               m
    3:6     velocity ξ̇, world                               m/s
    6:10    quaternion q (scalar first, body → world)       –
    10:13   body rates ν = (p, q, r)                        rad/s
    13:19   rotor speeds ω_1..ω_6 (motor lag only)          rad/s
    ======  ==============================================  =========

Inputs (``INPUT_SIZE = 6``): rotor speeds ``ω_1..ω_6`` (rad/s), without lag the actual speeds, with lag the
commanded speeds. The env's physical command is the same six speeds in ``[0, ω_max]``
(:func:`command_to_inputs` is the identity; a command outside the bounds is clipped by the env, not here).

Motor lag is a parameter, ``motor_time_constant`` (s); ``0`` switches it off. The ``firefly`` preset has the
RotorS lag of 0.025 s; the lag-free variant is ``dataclasses.replace(PRESETS["firefly"],
motor_time_constant=0.0)`` (a state built for one variant does not fit the other: 19 vs 13 entries).

Sources of the parameters:
- ``report``: the author's parameter file (GitHub ``zlingBryan/GIT_RWVTOLs``, Luukkonen 2011 quadrotor
  numbers, docs/physics.md §4): m 0.468 kg, I = 8.8e−3·I₃ kg·m², I_r 3.36e−5 kg·m², k 2.98e−6 N·s², b 1.14e−7
  N·m·s², l 0.225 m, no motor lag, the report's layout (rotors at 0°, 60°, …). The report gives no speed
  limit; ``ω_max = 1000 rad/s`` is chosen (3.9× hover thrust; hover ω ≈ 506.7 rad/s and the report's closed
  loop peaks at ≈ 556 rad/s, so the limit never binds on the report's task).
- ``firefly``: AscTec Firefly of RotorS (``rotors_description/urdf/firefly.xacro``): m 1.5 kg,
  I = diag(0.0347563, 0.0458929, 0.0806492) kg·m² (I_zz corrected, see below), arm 0.215 m, motor constant
  k 8.54858e−6 N·s², moment constant 0.016 m (so b = 0.016·k), ω_max 838 rad/s, motor time constant 0.025 s (up
  and down), rotors at 30°, 90°, 150°, 210°, 270°, 330° (front-left, left, back-left, back-right, right,
  front-right) spinning ccw, cw, ccw, cw, ccw, cw, i.e. s = (+1, −1, +1, −1, +1, −1); RotorS's drag moment
  ``−s·k_m·f`` matches the sign used here. I_r = 4.26e−6 kg·m² is RotorS's rotor box (0.1 × 0.015 × 0.003 m,
  5 g) without its ×10 simulation "slowdown" mass. RotorS's rotor hub height (0.037 m) does not change the
  torques of vertical thrust and is not modelled. Inertia: RotorS gives I_zz = 0.0977 kg·m², which violates the
  rigid-body triangle inequality (I_xx + I_yy = 0.0806492 < 0.0977: no mass distribution has these principal
  moments), and :class:`Params` rejects it. The preset keeps RotorS's I_xx and I_yy and sets
  ``I_zz = I_xx + I_yy = 0.0806492`` kg·m², the flat-body limit: the physically admissible value nearest to
  RotorS's (a real Firefly, with its battery below the arms, has a somewhat smaller I_zz; no better-sourced
  figure was found). This is a correction, not a measurement: the yaw inertia is 17 % below RotorS's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
from numba import njit, prange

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
from rwvtol_gym.spatial import rot_to_quat
from rwvtol_gym.vehicles._compiled import concatenate_blocks, normalize_quaternion, quaternion_to_rotation
from rwvtol_gym.vehicles._compiled import kinematics as _kinematics

#: State size without motor lag; with lag it is 19 (see :func:`state_size`).
STATE_SIZE = 13
INPUT_SIZE = 6
INPUT_NAMES = tuple(f"rotor_speed_{i}" for i in range(1, 7))
COMMAND_NAMES = INPUT_NAMES
#: Size of the optional rotor-speed block appended to the state with motor lag.
ROTOR_STATE_SIZE = 6

#: The report's layout: rotor i at (i−1)·60°, spins alternating from counter-clockwise.
REPORT_ROTOR_ANGLES = tuple(float(a) for a in np.deg2rad(np.arange(6) * 60.0))
#: RotorS Firefly: rotors at 30°, 90°, …, 330° (front-left first, counter-clockwise seen from above).
FIREFLY_ROTOR_ANGLES = tuple(float(a) for a in np.deg2rad(30.0 + np.arange(6) * 60.0))
ALTERNATING_SPINS = (1, -1, 1, -1, 1, -1)

_P, _V, _Q, _W, _RS = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13), slice(13, 19)


@dataclass(frozen=True)
class Params:
    """Physical parameters of the hexacopter (see the module docstring for sources)."""

    mass: float  # m, kg
    inertia_xx: float  # I[0, 0], kg·m²
    inertia_yy: float  # I[1, 1], kg·m²
    inertia_zz: float  # I[2, 2], kg·m²
    rotor_inertia: float  # I_r, inertia of one rotor about its spin axis, kg·m²
    thrust_coefficient: float  # k, thrust per rotor = k·ω², N·s²
    drag_coefficient: float  # b, drag torque per rotor = b·ω², N·m·s²
    arm_length: float  # l, distance CoM → rotor hub, m
    max_rotor_speed: float  # ω_max, largest rotor speed, rad/s
    motor_time_constant: float = 0.0  # τ_m, first-order motor lag (0: none), s
    rotor_angles: tuple[float, ...] = REPORT_ROTOR_ANGLES  # θ_i, hub azimuths in body axes, rad
    spin_directions: tuple[int, ...] = ALTERNATING_SPINS  # s_i, +1 ccw along +z_B, −1 cw
    gravity: float = 9.81  # g, m/s²

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            entries = value if f.name in ("rotor_angles", "spin_directions") else (value,)
            # Real numbers only: a float conversion would parse strings and drop imaginary parts.
            real = isinstance(entries, tuple | list) and all(
                isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_)
                for v in entries
            )
            if not (real and all(math.isfinite(v) for v in entries)):
                raise ValueError(f"Params.{f.name} must be finite real number(s), got {value!r}")
        positive = ("mass", "inertia_xx", "inertia_yy", "inertia_zz", "thrust_coefficient", "arm_length",
                    "max_rotor_speed")  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"Params.{name} must be > 0, got {getattr(self, name)}")
        # Zero drag, rotor inertia or gravity are idealisations the invariance tests use.
        for name in ("rotor_inertia", "drag_coefficient", "motor_time_constant", "gravity"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"Params.{name} must be >= 0, got {getattr(self, name)}")
        # A rigid body's principal moments obey the triangle inequality (equality: a flat body); the relative
        # slack admits a sum that rounds just below the third moment.
        inertia = (self.inertia_xx, self.inertia_yy, self.inertia_zz)
        for k, name in enumerate(("inertia_xx", "inertia_yy", "inertia_zz")):
            others = sum(inertia) - inertia[k]
            if not inertia[k] <= others * (1.0 + 1e-12):
                raise ValueError(
                    f"Params.{name} must be <= the sum of the other two principal moments ({others:.6g} kg·m², "
                    f"the triangle inequality of a rigid body), got {inertia[k]}"
                )
        if len(self.rotor_angles) != 6:
            raise ValueError(f"Params.rotor_angles must have 6 entries (rad), got {len(self.rotor_angles)}")
        if len(self.spin_directions) != 6 or any(s not in (1, -1) for s in self.spin_directions):
            raise ValueError(f"Params.spin_directions must be 6 entries of +1 or -1, got {self.spin_directions}")
        # Full rank of the unit-coefficient mixer: thrust, roll, pitch and yaw must all be commandable.
        theta = np.asarray(self.rotor_angles, dtype=float)
        unit = np.stack([np.ones(6), np.sin(theta), np.cos(theta), np.asarray(self.spin_directions, float)])
        if np.linalg.matrix_rank(unit, tol=1e-9) < 4:
            raise ValueError(
                "Params.rotor_angles/spin_directions must give an allocation of rank 4 (thrust, roll, pitch "
                f"and yaw independent), got angles {self.rotor_angles} and spins {self.spin_directions}"
            )

    @property
    def inertia(self) -> np.ndarray:
        """Body inertia matrix I (kg·m²), shape ``(3, 3)``."""
        return np.diag([self.inertia_xx, self.inertia_yy, self.inertia_zz])

    @property
    def inertia_diagonal(self) -> np.ndarray:
        """(I_xx, I_yy, I_zz) (kg·m²), shape ``(3,)``."""
        return np.array([self.inertia_xx, self.inertia_yy, self.inertia_zz])

    @property
    def has_motor_lag(self) -> bool:
        """Whether the rotor speeds are states (``motor_time_constant > 0``)."""
        return self.motor_time_constant > 0.0

    @property
    def spins(self) -> np.ndarray:
        """Spin signs s_i as floats, shape ``(6,)``."""
        return np.asarray(self.spin_directions, dtype=float)

    @property
    def max_thrust(self) -> float:
        """6·k·ω_max² (N): thrust with every rotor at full speed."""
        return 6.0 * self.thrust_coefficient * self.max_rotor_speed**2


PRESETS: dict[str, Params] = {
    "report": Params(
        mass=0.468,
        inertia_xx=8.8e-3,
        inertia_yy=8.8e-3,
        inertia_zz=8.8e-3,
        rotor_inertia=3.36e-5,
        thrust_coefficient=2.98e-6,
        drag_coefficient=1.14e-7,
        arm_length=0.225,
        max_rotor_speed=1000.0,
    ),
    "firefly": Params(
        mass=1.5,
        inertia_xx=0.0347563,
        inertia_yy=0.0458929,
        inertia_zz=0.0806492,  # RotorS's 0.0977 violates the triangle inequality; see the module docstring
        rotor_inertia=4.26e-6,
        thrust_coefficient=8.54858e-6,
        drag_coefficient=0.016 * 8.54858e-6,
        arm_length=0.215,
        max_rotor_speed=838.0,
        motor_time_constant=0.025,
        rotor_angles=FIREFLY_ROTOR_ANGLES,
    ),
}


def get_params(name_or_params: str | Params) -> Params:
    """A ``Params`` from a preset name (``"report"``, ``"firefly"``) or a ``Params`` (returned as is).

    Raises:
        ValueError: For an unknown preset name (the message lists the known names).
    """
    if isinstance(name_or_params, Params):
        return name_or_params
    if name_or_params not in PRESETS:
        raise ValueError(f"unknown hexacopter preset {name_or_params!r}; known: {sorted(PRESETS)}")
    return PRESETS[name_or_params]


def state_size(params: Params) -> int:
    """Length of the state vector: 13, or 19 with motor lag (the rotor speeds are appended)."""
    return STATE_SIZE + (ROTOR_STATE_SIZE if params.has_motor_lag else 0)


def rotor_positions(params: Params) -> np.ndarray:
    """Rotor hubs ``l·(cos θ_i, sin θ_i, 0)`` in body axes (m), shape ``(6, 3)``."""
    theta = np.asarray(params.rotor_angles, dtype=float)
    return params.arm_length * np.stack([np.cos(theta), np.sin(theta), np.zeros(6)], axis=-1)


def allocation_matrix(params: Params) -> np.ndarray:
    """The mixer ``A`` with ``(T, τ_x, τ_y, τ_z) = A·ω²`` (rotor-inertia term excluded), shape ``(4, 6)``.

    Built from the geometry: each rotor's thrust ``f_i = (0, 0, k)·ω_i²`` at ``r_i`` contributes
    ``r_i × f_i`` to ``(τ_x, τ_y)`` and its drag ``−s_i b ω_i²`` to ``τ_z``.
    """
    return _mixer(params).copy()


@lru_cache(maxsize=64)
def _mixer(params: Params) -> np.ndarray:
    # Cached per (hashable, frozen) Params: derivative() needs it at every RK4 stage.
    r = rotor_positions(params)
    f = np.zeros((6, 3))
    f[:, 2] = params.thrust_coefficient
    moment = np.cross(r, f)  # (6, 3): r_i × f_i per unit ω_i²
    moment[:, 2] += -params.spins * params.drag_coefficient
    A = np.vstack([f[:, 2], moment.T])
    A.setflags(write=False)
    return A


@lru_cache(maxsize=64)
def _allocation_pinv(params: Params) -> np.ndarray:
    P = np.linalg.pinv(_mixer(params))
    P.setflags(write=False)
    return P


def rotor_speeds_from_wrench(thrust: np.ndarray, torque: np.ndarray, params: Params) -> np.ndarray:
    """Rotor speeds for a desired thrust and body torque: ``ω² = A⁺·(T, τ)`` clipped to ``[0, ω_max²]``.

    The allocation has rank 4, so inside the bounds the wrench is met exactly; outside, each rotor saturates
    on its own (no priority between thrust and torques; the clip is what the report's controller does).

    Args:
        thrust: T (N), shape ``(...)``.
        torque: (τ_x, τ_y, τ_z) in body axes (N·m), shape ``(..., 3)``.
        params: The vehicle.

    Returns:
        Rotor speeds (rad/s), shape ``(..., 6)``.
    """
    T = np.asarray(thrust, dtype=float)
    tau = np.asarray(torque, dtype=float)
    wrench = np.concatenate([np.broadcast_to(T[..., None], np.broadcast_shapes(T.shape, tau.shape[:-1]) + (1,)),
                             np.broadcast_to(tau, np.broadcast_shapes(T.shape, tau.shape[:-1]) + (3,))],
                            axis=-1)  # fmt: skip
    w2 = _matvec(_allocation_pinv(params), wrench)
    return np.sqrt(np.clip(w2, 0.0, params.max_rotor_speed**2))


def _matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``M @ v`` over the last axes as an elementwise product and sum.

    Unlike ``@`` (BLAS picks gemv or gemm by shape, with different rounding), this rounds identically for
    one state and for a batch, so a batch of N gives bit for bit the N single results.
    """
    return np.sum(M * v[..., None, :], axis=-1)


def hover_rotor_speed(params: Params) -> np.ndarray:
    """Rotor speeds that hold a level hover, shape ``(6,)`` (rad/s).

    The minimum-norm solution of ``A·ω² = (m g, 0, 0, 0)``; for the presets' balanced layouts all six are
    ``√(m g/(6 k))`` (≈ 506.7 rad/s for ``report``, 535.6 rad/s for ``firefly``).

    Raises:
        ValueError: If that solution needs a negative ``ω²`` or a speed above ``ω_max``.
    """
    return _hover_rotor_speed(params).copy()


@lru_cache(maxsize=64)
def _hover_rotor_speed(params: Params) -> np.ndarray:
    # Cached per (hashable, frozen) Params: every reset of an env with motor lag starts its rotors here.
    w2 = _allocation_pinv(params) @ np.array([params.mass * params.gravity, 0.0, 0.0, 0.0])
    if np.any(w2 < 0.0) or np.any(w2 > params.max_rotor_speed**2):
        raise ValueError(f"no hover trim within [0, max_rotor_speed={params.max_rotor_speed}] for {params}")
    return np.sqrt(w2)


# ----------------------------------------------------------------------------------------------------------------
# Dynamics: one compiled per-row kernel (numba); the public batch-first functions wrap compiled row loops.
(_M, _G, _IXX, _IYY, _IZZ, _IR, _TAU, _LAG) = range(8)
_SPINS = slice(8, 14)
_MIXER = slice(14, 38)  # the 4×6 allocation matrix, row-major
_PVEC_SIZE = 38


@lru_cache(maxsize=64)
def params_vector(params: Params) -> np.ndarray:
    """The parameters as the kernel reads them: a read-only float64 vector (cached per ``Params``).

    It carries the geometry-derived mixer of :func:`allocation_matrix` (its single source), not the geometry.
    """
    p = params
    vec = np.empty(_PVEC_SIZE)
    vec[:8] = (p.mass, p.gravity, p.inertia_xx, p.inertia_yy, p.inertia_zz, p.rotor_inertia,
               p.motor_time_constant, float(p.has_motor_lag))  # fmt: skip
    vec[_SPINS] = p.spins
    vec[_MIXER] = _mixer(p).reshape(-1)
    vec.setflags(write=False)
    return vec


@row_kernel
def _derivative_row(x: np.ndarray, u: np.ndarray, e: np.ndarray, has_e: bool, p: np.ndarray, out: np.ndarray) -> None:
    """``ẋ`` of one state row into ``out`` (docs/physics.md §2); ``e`` = (world force, body torque) when ``has_e``."""
    lag = p[_LAG] != 0.0
    # Rotor speeds: states with motor lag (then ω̇ drives the reaction torque I_r ω̇), inputs without. (Indexed,
    # not sliced: a view would cost a reference count per call.)
    w0 = x[13] if lag else u[0]
    w1 = x[14] if lag else u[1]
    w2 = x[15] if lag else u[2]
    w3 = x[16] if lag else u[3]
    w4 = x[17] if lag else u[4]
    w5 = x[18] if lag else u[5]
    w = (w0, w1, w2, w3, w4, w5)
    # Aerodynamic wrench from the geometry-derived mixer: (T, τ_x, τ_y, τ_z) = A ω².
    T = 0.0
    tau_x = 0.0
    tau_y = 0.0
    tau_z = 0.0
    for j in range(6):
        wj2 = w[j] * w[j]
        T += p[14 + j] * wj2
        tau_x += p[20 + j] * wj2
        tau_y += p[26 + j] * wj2
        tau_z += p[32 + j] * wj2
    if lag:
        # ω̇_i = (ω_cmd,i − ω_i)/τ_m, and the reaction of accelerating the rotors, −Σ s_i I_r ω̇_i about z_B.
        spin_accel = 0.0
        for j in range(6):
            w_dot = (u[j] - w[j]) / p[_TAU]
            out[13 + j] = w_dot
            spin_accel += w_dot * p[8 + j]
        tau_z -= p[_IR] * spin_accel

    # Translation: m ξ̈ = −m g e3 + R(q)(0, 0, T) (+ f); only the third column of R(q) is needed.
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    _, _, r02, _, _, r12, _, _, r22 = quaternion_to_rotation(q0, q1, q2, q3)
    m = p[_M]
    out[0], out[1], out[2] = x[3], x[4], x[5]
    out[3] = r02 * (T / m)
    out[4] = r12 * (T / m)
    out[5] = r22 * (T / m) - p[_G]
    if has_e:
        out[3] += e[0] / m
        out[4] += e[1] / m
        out[5] += e[2] / m
        tau_x += e[3]
        tau_y += e[4]
        tau_z += e[5]

    # Rotation: I ν̇ = −ν × Iν − Γ + τ with the rotors' gyroscopic torque
    # Γ = I_r ν × (0, 0, ω_Γ) = I_r ω_Γ (ν_y, −ν_x, 0), ω_Γ = Σ s_i ω_i.
    nx, ny, nz = x[10], x[11], x[12]
    Ixx, Iyy, Izz = p[_IXX], p[_IYY], p[_IZZ]
    spin_sum = 0.0
    for j in range(6):
        spin_sum += w[j] * p[8 + j]
    gyro = p[_IR] * spin_sum
    hx, hy, hz = Ixx * nx, Iyy * ny, Izz * nz
    mx = tau_x - (ny * hz - nz * hy) - gyro * ny
    my = tau_y - (nz * hx - nx * hz) + gyro * nx
    mz = tau_z - (nx * hy - ny * hx)
    out[10] = mx / Ixx
    out[11] = my / Iyy
    out[12] = mz / Izz

    # q̇ = E(q) ν = ½ q ⊗ (0, ν).
    out[6] = 0.5 * (-q1 * nx - q2 * ny - q3 * nz)
    out[7] = 0.5 * (q0 * nx - q3 * ny + q2 * nz)
    out[8] = 0.5 * (q3 * nx + q0 * ny - q1 * nz)
    out[9] = 0.5 * (-q2 * nx + q1 * ny + q0 * nz)


@row_kernel
def _kinematics_row(x: np.ndarray, out: np.ndarray) -> None:
    for j in range(6):
        out[j] = x[j]
    R = quaternion_to_rotation(x[6], x[7], x[8], x[9])
    for j in range(9):
        out[6 + j] = R[j]
    for j in range(3):
        out[15 + j] = x[10 + j]


@row_kernel
def _kinematics_rows(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        _kinematics_row(x[i], out[i])


def kinematics(state: np.ndarray) -> np.ndarray:
    """World position, world velocity, R(q) (row-major) and body rates in one array, ``(..., 18)``."""
    return _kinematics(_kinematics_rows, state)


@row_kernel
def _project_row(x: np.ndarray) -> None:
    normalize_quaternion(x, 6)


@row_kernel
def _project_rows(rows: np.ndarray) -> None:
    for i in range(rows.shape[0]):
        normalize_quaternion(rows[i], 6)


@row_kernel
def _derivative_rows(x, u, e, has_e, p, out):
    map_rows(_derivative_row, x, u, e, has_e, p, out)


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


def _check_state_size(x: np.ndarray, params: Params | np.ndarray) -> int:
    if isinstance(params, np.ndarray):  # per-row parameter vectors: every row must have the state's lag flag
        lag = np.asarray(params)[..., _LAG] != 0.0
        if lag.size and not np.all(lag == lag.flat[0]):
            raise ValueError("per-row params must agree on the motor lag (it sets the state's length)")
        has_lag = bool(lag.flat[0]) if lag.size else False
    else:
        has_lag = params.has_motor_lag
    n = STATE_SIZE + (ROTOR_STATE_SIZE if has_lag else 0)
    if np.shape(x)[-1:] != (n,):
        got = np.shape(x)[-1] if np.ndim(x) else "a scalar"
        raise ValueError(f"state must have {n} entries for these params (motor lag: {has_lag}), got {got}")
    return n


def derivative(state: np.ndarray, inputs: np.ndarray, params: Params, external: np.ndarray | None = None) -> np.ndarray:
    """State derivative of the hexacopter (docs/physics.md §2), batch-first and pure.

    Args:
        state: States, shape ``(..., state_size(params))``.
        inputs: Rotor speeds ``ω`` (no lag) or commanded rotor speeds (lag), rad/s, shape ``(..., 6)``.
        params: The vehicle.
        external: Optional external wrench ``(..., 6)``: a force in the WORLD frame (N) added to ``m ξ̈`` and
            a torque in the BODY frame (N·m) added to ``I ν̇``; ``None`` for none.

    Returns:
        ``ẋ``, shape of the broadcast of ``state`` and ``inputs`` batch dims + ``(state_size(params),)``.

    Raises:
        ValueError: If the state length does not match ``state_size(params)``.
    """
    n = _check_state_size(state, params)
    return evaluate_compiled(_derivative_rows, state, inputs, external, params_vector(params), n, INPUT_SIZE)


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
        state: States ``(N, state_size(params))`` or one state.
        inputs: Inputs ``(N, 6)`` or ``(6,)``.
        params: The vehicle, or per-row parameter vectors ``(N, P)`` (rows of :func:`params_vector`, e.g. of
            each episode's randomised ``Params``), integrated in the same one compiled call.
        dt: Step (s).
        n_steps: Number of steps.
        external: External wrench ``(N, 6)`` or ``(6,)`` as in :func:`derivative`, or ``None``.

    Returns:
        ``(state, diverged)``.
    """
    pvecs = params_rows(params, params_vector, _PVEC_SIZE)
    _check_state_size(state, params)
    return integrate_compiled(_integrate_serial, _integrate_parallel, state, inputs, pvecs, dt, n_steps, external)


def project(state: np.ndarray) -> np.ndarray:
    """Renormalise the quaternion (report §3.3.3); the rest of the state is unchanged."""
    x = np.array(state, dtype=float)
    rows = np.ascontiguousarray(x.reshape(-1, x.shape[-1]))
    _project_rows(rows)
    return rows.reshape(x.shape)


# ----------------------------------------------------------------------------------------------------------------
# State construction and access
def make_state(
    position: np.ndarray,
    velocity: np.ndarray,
    rotation: np.ndarray,
    body_rates: np.ndarray,
    params: Params,
    rotor_speeds: np.ndarray | None = None,
) -> np.ndarray:
    """A state from physical quantities, batch-first.

    Args:
        position: ξ, world (m), shape ``(..., 3)``.
        velocity: ξ̇, world (m/s), shape ``(..., 3)``.
        rotation: R body → world, shape ``(..., 3, 3)`` (stored as the quaternion with ``q0 ≥ 0``).
        body_rates: ν (rad/s), shape ``(..., 3)``.
        params: The vehicle (decides whether rotor speeds are part of the state).
        rotor_speeds: Actual rotor speeds (rad/s), shape ``(..., 6)``, used only with motor lag; default
            the hover speeds (an episode starts with the motors spun up).

    Returns:
        States, shape ``(..., state_size(params))``.
    """
    parts = [np.asarray(position, float), np.asarray(velocity, float),
             rot_to_quat(np.asarray(rotation, float)), np.asarray(body_rates, float)]  # fmt: skip
    if params.has_motor_lag:
        parts.append(hover_rotor_speed(params) if rotor_speeds is None else np.asarray(rotor_speeds, float))
    return concatenate_blocks(parts)


def position(state: np.ndarray) -> np.ndarray:
    """ξ, world (m), shape ``(..., 3)``."""
    return np.asarray(state)[..., _P]


def velocity(state: np.ndarray) -> np.ndarray:
    """ξ̇, world (m/s), shape ``(..., 3)``."""
    return np.asarray(state)[..., _V]


def quaternion(state: np.ndarray) -> np.ndarray:
    """q (scalar first, body → world), shape ``(..., 4)``."""
    return np.asarray(state)[..., _Q]


def rotation(state: np.ndarray) -> np.ndarray:
    """R(q) body → world, shape ``(..., 3, 3)``."""
    R = kinematics(state)[..., 6:15]
    return R.reshape(R.shape[:-1] + (3, 3))


def body_rates(state: np.ndarray) -> np.ndarray:
    """ν = (p, q, r), body (rad/s), shape ``(..., 3)``."""
    return np.asarray(state)[..., _W]


def rotor_speeds(state: np.ndarray, params: Params | None = None) -> np.ndarray:
    """Actual rotor speeds (rad/s) of a state with motor lag, shape ``(..., 6)``.

    Raises:
        ValueError: If the state carries no rotor speeds (no motor lag).
    """
    x = np.asarray(state)
    expected = STATE_SIZE + ROTOR_STATE_SIZE
    if x.shape[-1] != expected or (params is not None and not params.has_motor_lag):
        raise ValueError(f"rotor speeds are states only with motor lag (state size {expected}), "
                         f"got state size {x.shape[-1]}")  # fmt: skip
    return x[..., _RS]


def hover_state(params: Params, position: np.ndarray = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Level hover at ``position`` (m): zero velocity and rates, q = (1, 0, 0, 0), rotors at hover speed."""
    p = np.asarray(position, dtype=float)
    return make_state(p, np.zeros_like(p), np.eye(3), np.zeros_like(p), params)


def hover_inputs(params: Params) -> np.ndarray:
    """Trim inputs: every rotor (commanded) at its hover speed, shape ``(6,)``."""
    return hover_rotor_speed(params)


# ----------------------------------------------------------------------------------------------------------------
# The env's physical command: the six rotor speeds
def command_bounds(params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the env's command (rotor speeds, rad/s): ``[0, ω_max]`` for each rotor."""
    return np.zeros(INPUT_SIZE), np.full(INPUT_SIZE, params.max_rotor_speed)


def command_to_inputs(command: np.ndarray, params: Params) -> np.ndarray:
    """Env command → model inputs: the identity (both are the six (commanded) rotor speeds, rad/s)."""
    return np.array(command, dtype=float)


def inputs_to_command(inputs: np.ndarray, params: Params) -> np.ndarray:
    """Model inputs → env command: the identity (see :func:`command_to_inputs`)."""
    return np.array(inputs, dtype=float)

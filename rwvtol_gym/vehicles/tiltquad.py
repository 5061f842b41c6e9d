"""Quadrotor with tilting propellers (report §3.4; Ryll, Bülthoff, Robuffo Giordano, ICRA 2012).

Four propeller groups sit at the ends of a "+" frame; each can be tilted about its arm by a servo. With the
four tilt angles the vehicle is fully actuated: position and attitude can be controlled independently.

Frames (DESIGN.md): world z up (gravity −z); body x forward, y left, z up; ``R`` maps body → world; ``ω`` are
body rates and ``Ṙ = R·S(ω)`` (the report's ``Ṙ = S(ω)R`` is wrong for body rates, PHYSICS.md §0.1).
Propeller ``i = 1..4`` has the frame ``R_Pi = Rz((i−1)π/2)·Rx(α_i)`` and the origin
``O_Pi = Rz((i−1)π/2)·(L, 0, 0)`` in body axes; it tilts about its own x axis (the arm) and spins about its
own z axis.

Model (PHYSICS.md §3, the report's simplified model with its typos corrected)::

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
  PHYSICS.md §4): m 0.65, I = diag(7.5e−5, 7.5e−5, 1.3e−5), L 0.1, k_f 0.3, k_m 0.1 in normalised units
  (k_f = 0.3 is not a physical propeller). The report states no actuator limits; the preset's limits are
  chosen wide so that they never bind on the report's task: ω̄ ∈ [0.1, 10] (hover ω̄ ≈ 2.31, so up to 19×
  hover thrust), |α| ≤ π/2 (thrust horizontal), |α̇| ≤ 50 rad/s (the DFL baseline on that task uses
  ω̄ ∈ [0.91, 3.21], |α| ≤ 0.25 rad, |α̇| ≤ 1.53 rad/s). Its drag-to-thrust-moment ratio k_m/(L·k_f) = 3.3
  (0.18 for the realistic preset) is unphysical: a static tilted hover exists only up to about 0.13 rad of
  roll or pitch before propeller 1 (or 4) would have to stop (:func:`tilted_hover_inputs`).
- ``realistic``: derived from a public NMPC tilting-quadrotor model (PHYSICS.md §4, unverified against Ryll's
  airframe): m 2.62 kg, I ≈ diag(0.0302, 0.0302, 0.0596) kg·m², L 0.2828 m, k_f 1.758e−5 N·s², k_m 8.79e−7
  N·m·s², ω̄ ∈ [0.1, 1]·1047 rad/s, |α| ≤ π/3, |α̇| ≤ 6 rad/s; hover ω̄ ≈ 604.6 rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.optimize import minimize

from rwvtol_gym.spatial import hat, project_to_so3, rot_x, rot_z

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
            if not np.isfinite(value):
                raise ValueError(f"Params.{f.name} must be finite, got {value}")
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


def _wrench_columns(axes: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Force and torque per unit ``w_i`` for propeller spin axes ``axes`` (..., 4, 3), as (..., 3, 4).

    Force column ``σ_i k_f n_i``; torque column ``O_Pi × σ_i k_f n_i − k_m n_i``. Both are linear in the axis
    ``n_i``, so the same map gives the α-derivatives when fed ``∂n_i/∂α_i``.
    """
    thrust = (SPIN_DIRECTIONS[:, None] * params.thrust_coefficient) * axes
    torque = cross(propeller_positions(params), thrust) - params.drag_coefficient * axes
    return np.swapaxes(thrust, -1, -2), np.swapaxes(torque, -1, -2)


def _spin_axes(alpha: np.ndarray) -> np.ndarray:
    """``n_i = R_Pi e3 = Rz_i·(0, −sin α_i, cos α_i)`` in body axes, shape ``(..., 4, 3)``.

    Written with the columns of Rz_i instead of forming R_Pi (the same product, a hot path of the
    controller); a test checks it against :func:`propeller_rotations`.
    """
    alpha = np.asarray(alpha, dtype=float)[..., None]
    return -np.sin(alpha) * _ARM_ROTATIONS[:, :, 1] + np.cos(alpha) * _ARM_ROTATIONS[:, :, 2]


def _spin_axes_derivative(alpha: np.ndarray) -> np.ndarray:
    """``∂n_i/∂α_i = Rz_i·Rx(α_i)·S(e1)·e3 = −R_Pi e2 = Rz_i·(0, −cos α_i, −sin α_i)``, ``(..., 4, 3)``."""
    alpha = np.asarray(alpha, dtype=float)[..., None]
    return -np.cos(alpha) * _ARM_ROTATIONS[:, :, 1] - np.sin(alpha) * _ARM_ROTATIONS[:, :, 2]


def allocation_matrices(alpha: np.ndarray, params: Params) -> tuple[np.ndarray, ...]:
    """``(F, τ, D_F, D_τ)`` in one pass, each ``(..., 3, 4)`` (what the DFL controller needs together)."""
    axes = np.stack([_spin_axes(alpha), _spin_axes_derivative(alpha)], axis=-3)
    thrust, torque = _wrench_columns(axes, params)
    return thrust[..., 0, :, :], torque[..., 0, :, :], thrust[..., 1, :, :], torque[..., 1, :, :]


def force_matrix(alpha: np.ndarray, params: Params) -> np.ndarray:
    """F(α): body force per unit ``w`` (N per rad²/s²), so the body force is ``F(α)·w``.

    Args:
        alpha: Tilt angles (rad), shape ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        F, shape ``(..., 3, 4)``.
    """
    return _wrench_columns(_spin_axes(alpha), params)[0]


def torque_matrix(alpha: np.ndarray, params: Params) -> np.ndarray:
    """τ(α): body torque about the CoM per unit ``w`` (thrust moments plus drag torques), ``(..., 3, 4)``."""
    return _wrench_columns(_spin_axes(alpha), params)[1]


def force_matrix_derivative(alpha: np.ndarray, params: Params) -> np.ndarray:
    """D_F(α): column i is ∂(column i of F)/∂α_i (column i of F depends on α_i only), ``(..., 3, 4)``."""
    return _wrench_columns(_spin_axes_derivative(alpha), params)[0]


def torque_matrix_derivative(alpha: np.ndarray, params: Params) -> np.ndarray:
    """D_τ(α): column i is ∂(column i of τ)/∂α_i, shape ``(..., 3, 4)``."""
    return _wrench_columns(_spin_axes_derivative(alpha), params)[1]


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
    batch = np.broadcast_shapes(p.shape[:-1], v.shape[:-1], R.shape[:-2], w.shape[:-1], a.shape[:-1])
    parts = [p, v, R.reshape(R.shape[:-2] + (9,)), w, a]
    return np.concatenate([np.broadcast_to(x, batch + x.shape[-1:]) for x in parts], axis=-1)


def effective_tilt_rates(alpha: np.ndarray, tilt_rates: np.ndarray, params: Params) -> np.ndarray:
    """α̇ after the tilt stops: a rate pushing an angle at or past ``±tilt_limit`` further out is zeroed.

    Args:
        alpha: Tilt angles (rad), ``(..., 4)``.
        tilt_rates: Commanded tilt rates w_α (rad/s), ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        α̇ (rad/s), ``(..., 4)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    rates = np.asarray(tilt_rates, dtype=float)
    blocked = ((alpha >= params.tilt_limit) & (rates > 0.0)) | ((alpha <= -params.tilt_limit) & (rates < 0.0))
    return np.where(blocked, 0.0, rates)


def derivative(state: np.ndarray, inputs: np.ndarray, params: Params) -> np.ndarray:
    """State derivative of the tilting quadrotor (equations in the module docstring).

    Args:
        state: States, shape ``(..., 22)``.
        inputs: ``(w_1..w_4, w_α1..w_α4)``, shape ``(..., 8)``: signed squared spin speeds (rad²/s²) and tilt
            rates (rad/s).
        params: Vehicle parameters.

    Returns:
        ẋ, shape ``(..., 22)``.
    """
    state = np.asarray(state, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    batch = np.broadcast_shapes(state.shape[:-1], inputs.shape[:-1])
    state = np.broadcast_to(state, batch + (STATE_SIZE,))
    inputs = np.broadcast_to(inputs, batch + (INPUT_SIZE,))
    w, w_alpha = inputs[..., :4], inputs[..., 4:]
    R = rotation(state)
    omega = body_rates(state)
    alpha = tilt_angles(state)

    # Body wrench of the four propeller groups (thrust + thrust moments + drag torques).
    F, tau = _wrench_columns(_spin_axes(alpha), params)
    force_body = np.einsum("...ij,...j->...i", F, w)
    torque_body = np.einsum("...ij,...j->...i", tau, w)

    acc = -params.gravity * _E3 + np.einsum("...ij,...j->...i", R, force_body) / params.mass
    I_diag = np.array([params.inertia_xx, params.inertia_yy, params.inertia_zz])
    omega_dot = (torque_body - cross(omega, I_diag * omega)) / I_diag
    R_dot = R @ hat(omega)

    out = np.empty(batch + (STATE_SIZE,))
    out[..., _P] = velocity(state)
    out[..., _V] = acc
    out[..., _R] = R_dot.reshape(batch + (9,))
    out[..., _W] = omega_dot
    out[..., _A] = effective_tilt_rates(alpha, w_alpha, params)
    return out


def project(state: np.ndarray) -> np.ndarray:
    """Re-orthonormalise R by SVD with the determinant fix (after each integrator step)."""
    state = np.array(state, dtype=float)
    state[..., _R] = project_to_so3(rotation(state)).reshape(state.shape[:-1] + (9,))
    return state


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

    For R_d = Rx(0.1) this gives α ≈ (−0.202, −0.005, +0.191, −0.005) on the realistic preset (PHYSICS.md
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
        F, tau = _wrench_columns(_spin_axes(x[:4]), params)
        w = x[4:] * w_h
        return np.concatenate([F @ w / weight - gravity_body, tau @ w / torque_scale])

    def jacobian(x: np.ndarray, gravity_body: np.ndarray | None = None) -> np.ndarray:
        F, tau = _wrench_columns(_spin_axes(x[:4]), params)
        DF, Dtau = _wrench_columns(_spin_axes_derivative(x[:4]), params)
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
    low = np.concatenate([np.full(4, params.rotor_speed_min), np.full(4, -params.tilt_rate_limit)])
    high = np.concatenate([np.full(4, params.rotor_speed_max), np.full(4, params.tilt_rate_limit)])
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
    low, high = command_bounds(params)
    c = np.clip(np.asarray(command, dtype=float), low, high)
    return np.concatenate([SPIN_DIRECTIONS * c[..., :4] ** 2, c[..., 4:]], axis=-1)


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

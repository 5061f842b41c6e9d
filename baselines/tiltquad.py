"""Dynamic feedback linearisation (DFL) of the tilting-propeller quadrotor (report §4.3; Ryll et al. 2012).

The model ``(p̈; ω̇) = f + J(α)·w`` has no ``w_α`` in it (rank J ≤ 4 < 6), so the inversion is done one
derivative higher, where the tilt rates appear (docs/physics.md §3, "Baseline")::

    p̈ = −g e3 + R F(α) w / m,          ω̇ = I⁻¹(τ(α) w − ω×Iω)
    (p⃛; ω̈) = A(x, w)·(ẇ; w_α) + b(x, w)
    A = [[R F/m,   R D_F diag(w)/m ],      b = [ R S(ω) F w / m            ]
         [I⁻¹ τ,   I⁻¹ D_τ diag(w)  ]]          [ −I⁻¹(ω̇×Iω + ω×Iω̇)       ]

(``D_F``, ``D_τ``: column i is ∂(column i)/∂α_i, from :mod:`rwvtol_gym.vehicles.tiltquad`). The controller
keeps ``w`` as its own state and integrates ``ẇ``; the plant receives ``w`` and ``w_α``. With the outer loops

    p⃛_r = p⃛_d + K_p1(p̈_d − p̈) + K_p2(ṗ_d − ṗ) + K_p3(p_d − p)        (third order; the report's "p̈_r")
    ω̈_r = ω̈_d + K_ω1(ω̇_d − ω̇) + K_ω2(ω_d − ω) + K_ω3 e_R,   e_R = ½ vee(RᵀR_d − R_dᵀR)

and ``(ẇ; w_α) = A⁺((p⃛_r; ω̈_r) − b) + (I8 − A⁺A) z`` the position error obeys exactly
``e⃛ + K_p1 ë + K_p2 ė + K_p3 e = 0`` (and the attitude error the same polynomial to first order in e_R).

Column scaling: ``ẇ`` is in rad²/s³ and ``w_α`` in rad/s; in physical units the ẇ columns of A are ~k_f/m
(7e−6 for the realistic preset) while the w_α columns are ~k_f w/m (2.5), so cond(A) reaches 5e6 and the
minimum-norm A⁺ spends nearly everything on tilting (peak tilt 0.55 rad on the report task). The
pseudo-inverse is therefore taken of ``A·D`` with ``D = diag(w_h·1₄, 1₄)`` (ẇ in units of the hover w_h
per second): both column groups become O(g/4) and the peak tilt drops to about 0.24 rad (docs/physics.md §3).

Gains: K_p = (7.5, 25.75, 15) (poles −0.718, −3.39 ± 3.06j). The report prints K_ω = (3, 3, 10), which fails
Routh's condition K1·K2 > K3 for s³ + 3s² + 3s + 10 (poles 0.040 ± 1.80j, unstable); its author's code
effectively used (10, 10, 10) (poles −9.01, −0.49 ± 0.93j), the default here
(:func:`report_gains_as_printed` keeps the printed ones for a test of that instability). Because the
linearisation is exact, these gains set the closed-loop error dynamics of ANY airframe: they are not
re-designed per preset. :func:`gains_from_poles` designs other gains from chosen poles in code.

Limits: the controller respects the tilt-rate bound, the tilt stops and the rotor-speed range
``σ_i w_i ∈ [ω_min², ω_max²]`` by clipping (which breaks the linearisation only while it acts) and reports a
per-row ``saturated`` flag. A rank-deficient A (e.g. ``w = 0``, where the D_F/D_τ block vanishes and
rank A = 4) raises ``ValueError`` by default instead of returning a silent NaN or a meaningless command;
``singular="lstsq"`` returns the truncated least-squares solution with a ``rank_deficient`` flag instead.

Time discretisation (the env, :class:`TiltQuadDFL` and :func:`simulate_zoh`): at each control instant t_k
the law is evaluated at the measured state and the controller's ``w_k``; the plant gets
``(w_k + ½dt·ẇ_k, w_α,k)`` held over the period (zero-order hold of the MEAN of the integrator's ramp, see
:func:`hold_w`) and then ``w_{k+1} = w_k + dt·ẇ_k`` (forward Euler on the controller's integrator). The hold
adds an O(dt) tracking error. Measured over t ∈ [20, 30] s of the report task, realistic preset
(max ‖p_d − p‖ / max ‖e_R‖; plant RK4 with one step per period, 1 ms steps in the last column):

    ============  =====================  =====================  ======================
    control dt    column-scaled, mean    unscaled A⁺, mean      column-scaled, hold w_k
    ============  =====================  =====================  ======================
    1 ms          2.4e−5 m / 1.7e−5 rad  3.8e−5 / 3.1e−4       –
    10 ms         2.4e−4 / 1.8e−4        3.8e−4 / 2.8e−3       1.5e−3 / 2.8e−2
    20 ms         4.7e−4 / 4.4e−4        7.3e−4 / 4.8e−3       3.1e−3 / 7.4e−2
    50 ms         1.2e−3 / 1.8e−3        1.8e−3 / 9.9e−3       diverges
    ============  =====================  =====================  ======================

An earlier review (docs/physics.md §9) quoted 1 ms → 3.7e−5 m / 3.0e−4 rad, 10 ms → 3.8e−4 / 2.9e−3,
20 ms → 7.4e−4 / 5.2e−3, 50 ms → 1.7e−3 / 1.0e−2: the middle column, i.e. those figures were taken with the
unscaled pseudo-inverse and a mean (or first-order) hold of w. :func:`simulate_continuous` instead integrates
``(x, w)`` together with RK4 (the law evaluated at every RK4 stage), the report's Simulink set-up, where the
errors decay to 2.5e−11 m / 2e−8 rad by 30 s at 1 ms (the review's figure; measured 2.64e−11 m / 2.59e−8 rad
on both presets).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import BaselinePolicy
from rwvtol_gym import plotting
from rwvtol_gym.integrators import rk4_step
from rwvtol_gym.simulate import simulate
from rwvtol_gym.spatial import attitude_error, hat, rot_to_euler_zyx, rot_x
from rwvtol_gym.tasks import Reference
from rwvtol_gym.vehicles import tiltquad
from rwvtol_gym.vehicles.tiltquad import Params

_E3 = np.array([0.0, 0.0, 1.0])


# --------------------------------------------------------------------------------------------------------
# Gains
# --------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Gains:
    """Gains of the DFL outer loops (each applied as a scalar times I₃).

    Attributes:
        position: ``(K_p1, K_p2, K_p3)``: error polynomial s³ + K_p1 s² + K_p2 s + K_p3 (1/s, 1/s², 1/s³).
        attitude: ``(K_ω1, K_ω2, K_ω3)``: the same for the attitude error e_R.
        null_space: ``k_z`` (1/s) of the optional null-space term ``z = (0, −k_z·α)``, which pulls the tilt
            angles towards 0 without disturbing the linearised outputs; 0 (off) by default as in the report.
    """

    position: tuple[float, float, float] = (7.5, 25.75, 15.0)
    attitude: tuple[float, float, float] = (10.0, 10.0, 10.0)
    null_space: float = 0.0

    def poles(self) -> dict[str, np.ndarray]:
        """Closed-loop error poles: roots of ``s³ + K1 s² + K2 s + K3`` for position and attitude."""
        return {
            "position": np.roots([1.0, *self.position]),
            "attitude": np.roots([1.0, *self.attitude]),
        }

    def is_stable(self) -> bool:
        """Routh-Hurwitz for a cubic with positive coefficients: K1·K2 > K3 in both triples."""
        return all(k[0] > 0 and k[2] > 0 and k[0] * k[1] > k[2] for k in (self.position, self.attitude))


def report_gains_as_printed() -> Gains:
    """The report's gains read literally, K_ω = (3, 3, 10): UNSTABLE (3·3 < 10; poles 0.040 ± 1.80j)."""
    return Gains(attitude=(3.0, 3.0, 10.0))


def gains_from_poles(position_poles: np.ndarray, attitude_poles: np.ndarray, null_space: float = 0.0) -> Gains:
    """Design gains by pole placement of the linearised error dynamics.

    After exact linearisation each error channel is the chain ``e⃛ = v``; with
    ``v = −K1 ë − K2 ė − K3 e`` the characteristic polynomial is ``s³ + K1 s² + K2 s + K3``, so the gains are
    the coefficients of ``Π (s − λ_i)``.

    Args:
        position_poles: Three poles (open left half plane; complex ones in conjugate pairs).
        attitude_poles: Three poles for the attitude loop.
        null_space: Null-space gain ``k_z`` (see :class:`Gains`).

    Returns:
        The gains.

    Raises:
        ValueError: If a set is not three poles in the open left half plane closed under conjugation.
    """
    out = []
    for name, poles in (("position_poles", position_poles), ("attitude_poles", attitude_poles)):
        poles = np.asarray(poles, dtype=complex)
        if poles.shape != (3,) or not np.all(poles.real < 0.0):
            raise ValueError(f"{name} must be three poles with negative real part, got {poles}")
        coeffs = np.poly(poles)
        if np.max(np.abs(coeffs.imag)) > 1e-9 * np.max(np.abs(coeffs)):
            raise ValueError(f"{name} must be closed under complex conjugation, got {poles}")
        out.append(tuple(float(c) for c in coeffs.real[1:]))
    return Gains(position=out[0], attitude=out[1], null_space=null_space)


# --------------------------------------------------------------------------------------------------------
# The control law (pure functions)
# --------------------------------------------------------------------------------------------------------


def _mv(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product ``M @ v`` over leading dimensions."""
    return np.einsum("...ij,...j->...i", M, v)


def _dfl_terms(state: np.ndarray, w: np.ndarray, params: Params) -> dict[str, np.ndarray]:
    """p̈, ω̇, A and b at ``state`` with the controller's ``w`` (one evaluation of the geometry)."""
    state = np.asarray(state, dtype=float)
    w = np.asarray(w, dtype=float)
    batch = np.broadcast_shapes(state.shape[:-1], w.shape[:-1])
    state = np.broadcast_to(state, batch + (tiltquad.STATE_SIZE,))
    w = np.broadcast_to(w, batch + (4,))
    R = tiltquad.rotation(state)
    omega = tiltquad.body_rates(state)
    alpha = tiltquad.tilt_angles(state)
    m = params.mass
    I_diag = np.array([params.inertia_xx, params.inertia_yy, params.inertia_zz])

    F, tau, DF, Dtau = tiltquad.allocation_matrices(alpha, params)

    Fw = _mv(F, w)
    I_omega = I_diag * omega
    p_ddot = -params.gravity * _E3 + _mv(R, Fw) / m
    omega_dot = (_mv(tau, w) - tiltquad.cross(omega, I_omega)) / I_diag

    RF = R @ F
    A = np.empty(batch + (6, 8))
    A[..., :3, :4] = RF / m
    A[..., :3, 4:] = (R @ DF) * w[..., None, :] / m
    A[..., 3:, :4] = tau / I_diag[:, None]
    A[..., 3:, 4:] = Dtau * w[..., None, :] / I_diag[:, None]
    b = np.empty(batch + (6,))
    b[..., :3] = _mv(R @ hat(omega), Fw) / m
    b[..., 3:] = -(tiltquad.cross(omega_dot, I_omega) + tiltquad.cross(omega, I_diag * omega_dot)) / I_diag
    return {"A": A, "b": b, "p_ddot": p_ddot, "omega_dot": omega_dot}


def model_accelerations(state: np.ndarray, w: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """``(p̈, ω̇)`` of the model at ``state`` with spin inputs ``w`` (the controller's, not measured).

    Args:
        state: Tilt-quad states, shape ``(..., 22)``.
        w: Signed squared spin speeds (rad²/s²), shape ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        World acceleration (m/s²) ``(..., 3)`` and body angular acceleration (rad/s²) ``(..., 3)``.
    """
    terms = _dfl_terms(state, w, params)
    return terms["p_ddot"], terms["omega_dot"]


def dfl_matrices(state: np.ndarray, w: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """The decoupling matrix and drift of ``(p⃛; ω̈) = A·(ẇ; w_α) + b`` (docs/physics.md §3 step 2).

    Args:
        state: Tilt-quad states, shape ``(..., 22)``.
        w: The controller's signed squared spin speeds (rad²/s²), shape ``(..., 4)``.
        params: Vehicle parameters.

    Returns:
        ``A`` with shape ``(..., 6, 8)`` (physical units) and ``b`` with shape ``(..., 6)``.
    """
    terms = _dfl_terms(state, w, params)
    return terms["A"], terms["b"]


@dataclass(frozen=True)
class DFLOutput:
    """One evaluation of the DFL law (batch-first).

    Attributes:
        w_dot: ẇ (rad²/s³), ``(..., 4)``: the controller integrates it into its state w.
        tilt_rates: w_α = α̇ sent to the servos (rad/s), ``(..., 4)``.
        saturated: ``(...)`` booleans: a tilt-rate, tilt-stop or rotor-speed limit clipped the command.
        rank_deficient: ``(...)`` booleans: A had rank < 6 (only with ``singular="lstsq"``).
    """

    w_dot: np.ndarray
    tilt_rates: np.ndarray
    saturated: np.ndarray
    rank_deficient: np.ndarray


def control_law(
    state: np.ndarray,
    w: np.ndarray,
    reference: Reference,
    params: Params,
    gains: Gains | None = None,
    dt: float | None = None,
    singular: str = "raise",
    rcond: float = 1e-9,
    column_scaling: bool = True,
) -> DFLOutput:
    """The DFL law: ``(ẇ; w_α) = D·(A·D)⁺((p⃛_r; ω̈_r) − b) + D·(I8 − (AD)⁺AD)·D⁻¹z`` with limits.

    Args:
        state: Measured tilt-quad states, shape ``(..., 22)``.
        w: The controller's integrated signed squared spin speeds (rad²/s²), shape ``(..., 4)``.
        reference: Desired p_d, ṗ_d, p̈_d, p⃛_d (world), R_d, ω_d, ω̇_d (body); ω̈_d is taken as 0 (the
            :class:`~rwvtol_gym.tasks.Reference` carries no snap of the attitude).
        params: Vehicle parameters.
        gains: Outer-loop gains (default :class:`Gains`: the stable (10, 10, 10) attitude gains).
        dt: Control period (s) when the law is run with a zero-order hold: the tilt rates and ẇ are then
            clipped so that ``α + dt·w_α`` stays within the tilt stops and ``w + dt·ẇ`` within the rotor-speed
            range. ``None`` (continuous time): tilt rates pushing an angle at its stop further are zeroed and
            ẇ pushing ``w`` out of range is zeroed at the bound.
        singular: ``"raise"``: a rank-deficient A raises ``ValueError``; ``"lstsq"``: the truncated
            least-squares solution is returned and flagged.
        rcond: Relative singular-value threshold for the rank of the (row- and column-) scaled A.
        column_scaling: Take the pseudo-inverse of ``A·D`` (default, see the module docstring); ``False``
            uses the plain minimum-norm A⁺ in physical units (kept to show what the scaling buys).

    Returns:
        :class:`DFLOutput`.

    Raises:
        ValueError: If A is rank-deficient (``singular="raise"``), e.g. at ``w = 0``; or for a bad
            ``singular`` argument.
    """
    if singular not in ("raise", "lstsq"):
        raise ValueError(f"singular must be 'raise' or 'lstsq', got {singular!r}")
    gains = Gains() if gains is None else gains
    state = np.asarray(state, dtype=float)
    w = np.asarray(w, dtype=float)
    terms = _dfl_terms(state, w, params)
    A, b = terms["A"], terms["b"]
    batch = b.shape[:-1]
    state = np.broadcast_to(state, batch + (tiltquad.STATE_SIZE,))
    w = np.broadcast_to(w, batch + (4,))
    R = tiltquad.rotation(state)
    omega = tiltquad.body_rates(state)
    alpha = tiltquad.tilt_angles(state)

    # Outer loops: third-order position error dynamics and the attitude loop on e_R.
    k1, k2, k3 = gains.position
    jerk_r = (
        reference.jerk
        + k1 * (reference.acceleration - terms["p_ddot"])
        + k2 * (reference.velocity - tiltquad.velocity(state))
        + k3 * (reference.position - tiltquad.position(state))
    )
    c1, c2, c3 = gains.attitude
    e_R = attitude_error(R, reference.rotation)
    omega_ddot_r = c1 * (reference.body_accel - terms["omega_dot"]) + c2 * (reference.body_rates - omega) + c3 * e_R
    rhs = np.concatenate([np.broadcast_to(jerk_r, batch + (3,)), omega_ddot_r], axis=-1) - b

    # Column scaling D = diag(w_h·1₄, 1₄) (see module docstring). Rows are normalised too, for a rank test
    # that does not depend on units; with full row rank this leaves the minimum-norm solution unchanged.
    col = np.concatenate([np.full(4, params.hover_w if column_scaling else 1.0), np.ones(4)])
    A_s = A * col
    row = np.linalg.norm(A_s, axis=-1, keepdims=True)
    row = np.where(row > 0.0, row, 1.0)
    U, sv, Vt = np.linalg.svd(A_s / row, full_matrices=True)
    keep = sv > sv[..., :1] * rcond
    rank = np.sum(keep, axis=-1)
    rank_deficient = rank < 6
    if singular == "raise" and np.any(rank_deficient):
        raise ValueError(
            f"DFL decoupling matrix A has rank {int(np.min(rank))} < 6 (w = {w[rank_deficient][0]}); "
            "the tilt rates cannot be assigned. Start the integrated w at hover_inputs(params)[:4], never 0, "
            "and keep every |w_i| > 0"
        )
    sv_inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0), 0.0)
    # u_s = (A_s/row)⁺ (rhs/row) = V S⁺ Uᵀ (rhs/row): the exact minimum-norm solution of A_s u_s = rhs at
    # rank 6, the row-normalised least-squares one (flagged) below it.
    V = np.swapaxes(Vt, -1, -2)[..., :, :6]
    u_s = _mv(V, sv_inv * _mv(np.swapaxes(U, -1, -2), rhs / row[..., 0]))
    if gains.null_space != 0.0:
        z_s = np.concatenate([np.zeros(batch + (4,)), -gains.null_space * alpha], axis=-1)
        Vr = np.swapaxes(Vt, -1, -2) * np.concatenate([keep, np.zeros(batch + (2,), bool)], -1)[..., None, :]
        u_s = u_s + z_s - _mv(Vr, _mv(np.swapaxes(Vr, -1, -2), z_s))
    u = u_s * col
    w_dot, tilt_rates = u[..., :4], u[..., 4:]

    # Limits, in the order the hardware imposes them.
    limit = params.tilt_limit
    rate_max = params.tilt_rate_limit
    clipped_rates = np.clip(tilt_rates, -rate_max, rate_max)
    sw = tiltquad.SPIN_DIRECTIONS * w  # spin magnitudes squared, >= 0 when each rotor spins its own way
    sw_dot = tiltquad.SPIN_DIRECTIONS * w_dot
    w_lo, w_hi = params.rotor_speed_min**2, params.rotor_speed_max**2
    if dt is None:
        clipped_rates = tiltquad.effective_tilt_rates(alpha, clipped_rates, params)
        sw_dot_c = np.where(((sw >= w_hi) & (sw_dot > 0.0)) | ((sw <= w_lo) & (sw_dot < 0.0)), 0.0, sw_dot)
    else:
        lo = np.minimum((-limit - alpha) / dt, 0.0)
        hi = np.maximum((limit - alpha) / dt, 0.0)
        clipped_rates = np.clip(clipped_rates, lo, hi)
        sw_dot_c = np.clip(sw_dot, np.minimum((w_lo - sw) / dt, 0.0), np.maximum((w_hi - sw) / dt, 0.0))
    w_dot_c = tiltquad.SPIN_DIRECTIONS * sw_dot_c
    saturated = np.any(clipped_rates != tilt_rates, axis=-1) | np.any(w_dot_c != w_dot, axis=-1)
    return DFLOutput(w_dot_c, clipped_rates, saturated, rank_deficient)


def hold_w(w: np.ndarray, w_dot: np.ndarray, dt: float, hold: str = "midpoint") -> np.ndarray:
    """The spin input held over one control period while the controller's w ramps ``w → w + dt·ẇ``.

    ``"midpoint"`` (default) holds ``w + ½dt·ẇ``, the ramp's mean over the period, which cancels the hold's
    half-period lag to first order; ``"start"`` holds ``w`` itself. On the realistic preset over
    t ∈ [20, 30] s of the report task (column-scaled law) the midpoint hold gives 2.4e−4 m / 1.8e−4 rad at
    10 ms, the start hold 1.5e−3 m / 2.8e−2 rad (and diverges at 50 ms). Both lie between ``w`` and the
    next w, so they respect the rotor-speed range whenever those do.

    Args:
        w: The controller's w at the start of the period, ``(..., 4)``.
        w_dot: ẇ from :func:`control_law`, ``(..., 4)``.
        dt: Control period (s).
        hold: ``"midpoint"`` or ``"start"``.

    Returns:
        The held w, ``(..., 4)``.

    Raises:
        ValueError: For an unknown ``hold``.
    """
    if hold == "midpoint":
        return w + 0.5 * dt * w_dot
    if hold == "start":
        return np.array(w, dtype=float)
    raise ValueError(f"hold must be 'midpoint' or 'start', got {hold!r}")


# --------------------------------------------------------------------------------------------------------
# The policy (env interface)
# --------------------------------------------------------------------------------------------------------


class TiltQuadDFL(BaselinePolicy):
    """The report's DFL tracking controller as an SB3-style policy for the TiltQuad envs.

    Controller state ``self._ctrl_state``: the integrated ``w`` (rad²/s², signed), shape ``(N, 4)``; reset to
    the hover ``w_h·(+1, −1, +1, −1)`` at each episode start (never 0: A has rank 4 there).
    :meth:`control` returns the env's physical command: rotor speed magnitudes ``ω̄_i = √(σ_i w̃_i)`` (rad/s)
    of the held ``w̃ = w + ½·control_dt·ẇ`` and tilt rates (rad/s), then advances ``w ← w + control_dt·ẇ``
    (error figures of this zero-order hold in the module docstring: 10 ms gives 2.4e−4 m / 1.8e−4 rad on the
    realistic preset, against 3.8e−4 m / 2.9e−3 rad quoted for the unscaled law, docs/physics.md §9).
    ``self.saturation_count`` counts, per batch row, the control steps on which a limit clipped the command.

    Args:
        env: A TiltQuad env (its ``decode_observation`` must give ``tilt_angles``).
        gains: Outer-loop gains (default :class:`Gains`).
    """

    vehicle = "TiltQuad"

    def __init__(self, env: gym.Env, gains: Gains | None = None) -> None:
        super().__init__(env)
        self.gains = Gains() if gains is None else gains
        self.saturation_count: np.ndarray = np.zeros(0, dtype=int)

    def reset_state(self, batch: int, mask: np.ndarray | None = None) -> None:
        """Set the integrated ``w`` of the masked rows (all when ``None``) to hover."""
        w_hover = tiltquad.hover_inputs(self.params)[:4]
        if mask is None or self._ctrl_state is None or self._batch_size() != batch:
            self._ctrl_state = np.tile(w_hover, (batch, 1))
            self.saturation_count = np.zeros(batch, dtype=int)
        else:
            mask = np.asarray(mask, dtype=bool).reshape(batch)
            self._ctrl_state[mask] = w_hover
            self.saturation_count[mask] = 0

    def control(self, obs: dict[str, Any]) -> np.ndarray:
        """Rotor speed magnitudes (rad/s) and tilt rates (rad/s), shape ``(N, 8)``, for decoded observations."""
        state = tiltquad.make_state(
            obs["position"],
            obs["velocity"],
            obs["rotation"],
            obs["body_rates"],
            self.params,
            tilt_angles=obs["tilt_angles"],
        )
        w = self._ctrl_state
        out = control_law(state, w, obs["reference"], self.params, self.gains, self.control_dt, "lstsq")
        held = hold_w(w, out.w_dot, self.control_dt, "midpoint")
        command = tiltquad.inputs_to_command(np.concatenate([held, out.tilt_rates], axis=-1), self.params)
        self._ctrl_state = w + self.control_dt * out.w_dot
        self.saturation_count = self.saturation_count + (out.saturated | out.rank_deficient)
        return command


# --------------------------------------------------------------------------------------------------------
# Simulation of the report's task
# --------------------------------------------------------------------------------------------------------


REPORT_ROTATION_D = rot_x(0.1)
"""R_d = Rx(+0.1) as the report's text says; its printed matrix is Rx(−0.1) (docs/physics.md §0.7)."""


def report_reference(t: np.ndarray | float, rotation_d: np.ndarray = REPORT_ROTATION_D) -> Reference:
    """The report's reference: x_d = cos t, y_d = 0, z_d = sin t (its third line mislabels z as x), R_d fixed.

    Args:
        t: Time(s) (s), scalar or shape ``(K,)``.
        rotation_d: Constant desired attitude (default Rx(+0.1)).

    Returns:
        A :class:`Reference` with leading shape ``t.shape``.
    """
    t = np.asarray(t, dtype=float)
    c, s, z = np.cos(t), np.sin(t), np.zeros_like(t)
    p = np.stack([c, z, s], -1)
    v = np.stack([-s, z, c], -1)
    a = np.stack([-c, z, -s], -1)
    j = np.stack([s, z, -c], -1)
    zero3 = np.zeros(t.shape + (3,))
    R = np.broadcast_to(np.asarray(rotation_d, dtype=float), t.shape + (3, 3)).copy()
    return Reference(p, v, a, j, R, zero3, zero3)


def report_initial_state(params: Params) -> np.ndarray:
    """The report's initial condition: p0 = (1, 0, 0), v0 = (0, 0, 1), R0 = I, ω0 = 0, α0 = 0."""
    return tiltquad.make_state([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], np.eye(3), np.zeros(3), params)


@dataclass(frozen=True)
class ClosedLoopRun:
    """A closed-loop run sampled at the control instants.

    Attributes:
        t: Times (s), ``(K + 1,)``.
        states: Plant states, ``(K + 1, 22)``.
        w: Controller's integrated w (rad²/s²), ``(K + 1, 4)``.
        tilt_rates: Tilt rates held over ``[t_k, t_{k+1})`` (rad/s), ``(K, 4)``.
        saturated: Per-step saturation flags, ``(K,)``.
        position_error: ‖p_d − p‖ (m), ``(K + 1,)``.
        attitude_error: ‖e_R‖ (rad to first order; ≈ sin of the geodesic angle), ``(K + 1,)``.
    """

    t: np.ndarray
    states: np.ndarray
    w: np.ndarray
    tilt_rates: np.ndarray
    saturated: np.ndarray
    position_error: np.ndarray
    attitude_error: np.ndarray


def _errors(t: np.ndarray, states: np.ndarray, reference: Callable[[np.ndarray], Reference]):
    ref = reference(t)
    e_p = np.linalg.norm(ref.position - tiltquad.position(states), axis=-1)
    # ‖e_R‖ rather than the geodesic angle: arccos cannot resolve angles below ~1e−8 in float64.
    e_R = np.linalg.norm(attitude_error(tiltquad.rotation(states), ref.rotation), axis=-1)
    return e_p, e_R


def simulate_continuous(
    params: Params,
    state0: np.ndarray,
    reference: Callable[[np.ndarray], Reference],
    gains: Gains | None = None,
    t_final: float = 30.0,
    dt: float = 1e-3,
) -> ClosedLoopRun:
    """Closed loop with the controller's integrator inside the ODE: ``(x, w, t)`` advanced together by RK4.

    The law is evaluated at every RK4 stage (no hold), as in the report's Simulink model; after each step R is
    projected onto SO(3). Rank-deficient A raises (see :func:`control_law`).

    Args:
        params: Vehicle parameters.
        state0: Initial plant state ``(22,)``; the controller starts at hover w.
        reference: ``reference(t) -> Reference`` for scalar ``t``.
        gains: Outer-loop gains.
        t_final: Duration (s).
        dt: RK4 step (s).

    Returns:
        :class:`ClosedLoopRun`; stops early if the state becomes non-finite.
    """
    gains = Gains() if gains is None else gains
    n = tiltquad.STATE_SIZE

    stages: list[DFLOutput] = []
    w_lo, w_hi = params.rotor_speed_min**2, params.rotor_speed_max**2

    def f(z: np.ndarray, _u: np.ndarray, _p: Any) -> np.ndarray:
        x, w, t = z[:n], z[n : n + 4], z[-1]
        out = control_law(x, w, reference(t), params, gains)
        stages.append(out)
        x_dot = tiltquad.derivative(x, np.concatenate([w, out.tilt_rates]), params)
        return np.concatenate([x_dot, out.w_dot, [1.0]])

    z = np.concatenate([np.asarray(state0, dtype=float), tiltquad.hover_inputs(params)[:4], [0.0]])
    steps = int(round(t_final / dt))
    zs, rates, sat = [z], [], []
    no_input = np.zeros(0)
    for k in range(steps):
        stages.clear()
        z = rk4_step(f, z, no_input, None, dt)
        # The first RK4 stage is the law at (x_k, w_k, t_k): log it as the step's command.
        rates.append(stages[0].tilt_rates)
        sat.append(any(bool(s.saturated) for s in stages))
        z[:n] = tiltquad.project(z[:n])
        # An RK4 step can carry w past a rotor-speed bound that the law only enforces as a rate: clamp it.
        z[n : n + 4] = tiltquad.SPIN_DIRECTIONS * np.clip(tiltquad.SPIN_DIRECTIONS * z[n : n + 4], w_lo, w_hi)
        z[-1] = (k + 1) * dt  # exact time, no drift from summing dt
        zs.append(z)
        if not np.all(np.isfinite(z)):
            break
    Z = np.array(zs)
    t = np.arange(len(Z)) * dt
    e_p, e_R = _errors(t, Z[:, :n], reference)
    return ClosedLoopRun(t, Z[:, :n], Z[:, n : n + 4], np.array(rates), np.array(sat), e_p, e_R)


def simulate_zoh(
    params: Params,
    state0: np.ndarray,
    reference: Callable[[np.ndarray], Reference],
    gains: Gains | None = None,
    t_final: float = 30.0,
    control_dt: float = 1e-2,
    substeps: int = 10,
    hold: str = "midpoint",
    column_scaling: bool = True,
) -> ClosedLoopRun:
    """Closed loop as the env runs it: law at the control instants, inputs held, w by forward Euler.

    Args:
        params: Vehicle parameters.
        state0: Initial plant state ``(22,)``; the controller starts at hover w.
        reference: ``reference(t) -> Reference`` for scalar ``t``.
        gains: Outer-loop gains.
        t_final: Duration (s).
        control_dt: Control period (s).
        substeps: RK4 plant steps per control period.
        hold: Which w the plant holds over a period (see :func:`hold_w`).
        column_scaling: Passed to :func:`control_law`.

    Returns:
        :class:`ClosedLoopRun`.
    """
    gains = Gains() if gains is None else gains
    w = [tiltquad.hover_inputs(params)[:4]]
    sat = []

    def controller(t: float, x: np.ndarray) -> np.ndarray:
        out = control_law(x, w[-1], reference(t), params, gains, dt=control_dt, column_scaling=column_scaling)
        held = hold_w(w[-1], out.w_dot, control_dt, hold)
        w.append(w[-1] + control_dt * out.w_dot)
        sat.append(bool(out.saturated))
        return np.concatenate([held, out.tilt_rates])

    traj = simulate(tiltquad, state0, controller, params, t_final, control_dt, substeps)
    e_p, e_R = _errors(traj.t, traj.states, reference)
    W = np.array(w)[: len(traj.t)]
    return ClosedLoopRun(traj.t, traj.states, W, traj.inputs[:, 4:], np.array(sat), e_p, e_R)


def _window_max(run: ClosedLoopRun, t0: float, t1: float) -> tuple[float, float]:
    m = (run.t >= t0 - 1e-9) & (run.t <= t1 + 1e-9)
    return float(np.max(run.position_error[m])), float(np.max(run.attitude_error[m]))


def _summary(run: ClosedLoopRun, params: Params) -> dict[str, float]:
    alpha = tiltquad.tilt_angles(run.states)
    speeds = np.sqrt(np.abs(run.w))
    # The last 10 s: t ∈ [20, 30] s on the report's 30 s run, the window of the ZOH errors in docs/physics.md §3.
    e_p_win, e_R_win = _window_max(run, max(0.0, run.t[-1] - 10.0), run.t[-1])
    return {
        "position_error_final": float(run.position_error[-1]),
        "attitude_error_final": float(run.attitude_error[-1]),
        "position_error_max_last_10s": e_p_win,
        "attitude_error_max_last_10s": e_R_win,
        "max_abs_tilt": float(np.max(np.abs(alpha))),
        "max_abs_tilt_rate": float(np.max(np.abs(run.tilt_rates))),
        "rotor_speed_min": float(np.min(speeds)),
        "rotor_speed_max": float(np.max(speeds)),
        "hover_rotor_speed": params.hover_rotor_speed,
        "saturated_steps": int(np.sum(run.saturated)),
    }


def reproduce_report(
    out_dir: str | Path,
    dt: float = 1e-3,
    t_final: float = 30.0,
    presets: tuple[str, ...] = ("report", "realistic"),
    extra_runs: bool = True,
) -> dict[str, Any]:
    """Reproduce report §4.3 (figures 4.10-4.18) on the report and realistic presets.

    Task: p0 = (1, 0, 0), v0 = (0, 0, 1), R0 = I, ω0 = 0; x_d = cos t, y_d = 0, z_d = sin t;
    R_d = Rx(+0.1) (the report prints Rx(−0.1)); stable gains K_ω = (10, 10, 10). Each preset is run with the
    continuous closed loop (:func:`simulate_continuous`, RK4 at ``dt``; the report's Simulink set-up).

    Args:
        out_dir: Folder for the PNG figures (created).
        dt: RK4 step of the continuous runs (s); the report's Simulink step was 1e−4 s.
        t_final: Duration (s).
        presets: Which parameter presets to run and plot.
        extra_runs: Also run, on the realistic preset, the env's zero-order hold at 10 ms
            (:func:`simulate_zoh`, 1 ms plant steps) and the report's printed gains K_ω = (3, 3, 10)
            (continuous, RK4 10 ms), whose attitude error grows.

    Returns:
        Key numbers per run (final and last-10-s maximum errors, peak tilt and tilt rate, rotor-speed range,
        saturated steps) and, for the plotted runs, the figure paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gains = Gains()
    results: dict[str, Any] = {}
    note = (
        "Departures from the report: R_d = Rx(+0.1) (report prints Rx(-0.1)); K_w = (10,10,10) (printed (3,3,10)"
        " is unstable); z_d = sin t (report line mislabels it x_d); Rdot = R S(w); w integrator starts at hover."
    )
    for preset in presets:
        params = tiltquad.get_params(preset)
        run = simulate_continuous(params, report_initial_state(params), report_reference, gains, t_final, dt)
        summary = _summary(run, params)
        summary["figures"] = _report_figures(run, out, preset, note + f" Preset {preset!r}, RK4 {dt * 1e3:g} ms.")
        results[preset] = summary
    if extra_runs:
        params = tiltquad.get_params("realistic")
        x0 = report_initial_state(params)
        zoh = simulate_zoh(params, x0, report_reference, gains, t_final, 1e-2, 10)
        results["realistic_zoh_10ms"] = _summary(zoh, params)
        printed = simulate_continuous(params, x0, report_reference, report_gains_as_printed(), t_final, 1e-2)
        results["realistic_printed_gains"] = _summary(printed, params)
    return results


def _report_figures(run: ClosedLoopRun, out: Path, preset: str, caption: str) -> list[str]:
    t = run.t
    ref = report_reference(t)
    p = tiltquad.position(run.states)
    R = tiltquad.rotation(run.states)
    paths = []
    for fig, axis, name in (("4_10", 0, "x"), ("4_11", 1, "y"), ("4_12", 2, "z")):
        paths.append(
            plotting.plot_timeseries(
                t,
                {name: p[:, axis], f"ref {name}_d": ref.position[:, axis]},
                f"{name} [m]",
                f"Fig. {fig.replace('_', '.')}: {name} coordinate vs time ({preset})",
                out / f"tiltquad_{preset}_fig{fig}_{name}.png",
                caption=caption,
            )
        )
    alpha = tiltquad.tilt_angles(run.states)
    paths.append(
        plotting.plot_timeseries(
            t,
            {f"alpha_{i + 1}": alpha[:, i] for i in range(4)},
            "tilt angle [rad]",
            f"Fig. 4.13: tilt angles ({preset})",
            out / f"tiltquad_{preset}_fig4_13_tilt.png",
            caption="The report's Fig. 4.13 has no caption in the text; the tilt angles are drawn here. " + caption,
        )
    )
    floor = 1e-16
    paths.append(
        plotting.plot_timeseries(
            t,
            {"|p_d - p|": np.maximum(run.position_error, floor)},
            "position error [m]",
            f"Fig. 4.14: position error ({preset})",
            out / f"tiltquad_{preset}_fig4_14_position_error.png",
            logy=True,
            caption=caption,
        )
    )
    euler = rot_to_euler_zyx(R)
    paths.append(
        plotting.plot_timeseries(
            t,
            {"|e_R|": np.maximum(run.attitude_error, floor)},
            "posture error |e_R| [rad]",
            f"Fig. 4.15: posture error ({preset}); final roll {euler[-1, 0]:.4f} rad",
            out / f"tiltquad_{preset}_fig4_15_posture_error.png",
            logy=True,
            caption=caption,
        )
    )
    paths.append(
        plotting.plot_trajectory_3d(
            p,
            R,
            f"Fig. 4.16: trajectory ({preset}); blue executed, red reference",
            out / f"tiltquad_{preset}_fig4_16_trajectory.png",
            reference=ref.position,
            n_frames=0,
        )
    )
    # The report's step was 1e−4 s: its "first 20000 steps" are t < 2 s, "from step 50000" is t >= 5 s.
    t_late = 5.0 if t[-1] > 10.0 else 0.5 * t[-1]  # shorter runs: their second half
    windows = (("4_17", t <= 2.0, "t in [0, 2] s"), ("4_18", t >= t_late, f"t in [{t_late:g}, {t[-1]:g}] s"))
    for fig, mask, label in windows:
        idx = np.flatnonzero(mask)
        frames = idx[np.linspace(0, len(idx) - 1, 10).astype(int)] - idx[0]
        paths.append(
            plotting.plot_trajectory_3d(
                p[idx],
                R[idx],
                f"Fig. {fig.replace('_', '.')}: posture along the trajectory, {label} ({preset})",
                out / f"tiltquad_{preset}_fig{fig}_postures.png",
                reference=ref.position[idx],
                frames=list(frames),
            )
        )
    return [str(x) for x in paths]


def open_loop(out_dir: str | Path, preset: str = "realistic", t_final: float = 4.0, dt: float = 1e-3) -> dict:
    """Report §3.4.3 open-loop run: hover inputs plus a tilt-rate pulse on propellers 1 and 3.

    From level hover the rotors keep the hover w while propellers 1 and 3 are tilted in opposite directions
    at 0.2 rad/s for t ∈ [0.5, 1.5) s (α1 → −0.2, α3 → +0.2 rad, then held). With α = (−a, 0, a, 0) the body
    wrench per docs/physics.md §3 is F·w = k_f w_h (0, 2 sin a, 2 + 2 cos a) and
    τ·w = (0, −2 k_m w_h sin a, 2 k_m w_h (1 − cos a)): a sideways push along +y (the over-actuation), a
    small loss of lift, and a pitch moment from the tilted drag torques that nothing counters: open loop the
    vehicle pitches over and falls (the report shows no numbers for its open-loop run to compare with).

    Args:
        out_dir: Folder for the PNG figures.
        preset: Parameter preset.
        t_final: Duration (s).
        dt: RK4 step (s).

    Returns:
        Final position, Euler angles and tilt angles, and the figure paths.
    """
    params = tiltquad.get_params(preset)
    out = Path(out_dir)
    u_hover = tiltquad.hover_inputs(params)

    def inputs(t: float, _x: np.ndarray) -> np.ndarray:
        u = u_hover.copy()
        if 0.5 <= t < 1.5 - 1e-12:
            u[4:] = (-0.2, 0.0, 0.2, 0.0)
        return u

    traj = simulate(tiltquad, tiltquad.hover_state(params), inputs, params, t_final, dt)
    p = tiltquad.position(traj.states)
    R = tiltquad.rotation(traj.states)
    euler = rot_to_euler_zyx(R)
    alpha = tiltquad.tilt_angles(traj.states)
    cap = f"Open loop ({preset}): hover w, tilt rates (-0.2, 0, 0.2, 0) rad/s for t in [0.5, 1.5) s."
    figs = [
        plotting.plot_timeseries(
            traj.t, {k: p[:, i] for i, k in enumerate("xyz")}, "position [m]", "Open loop: position",
            out / f"tiltquad_{preset}_open_loop_position.png", caption=cap,
        ),
        plotting.plot_timeseries(
            traj.t, {k: euler[:, i] for i, k in enumerate(("roll", "pitch", "yaw"))}, "angle [rad]",
            "Open loop: ZYX Euler angles", out / f"tiltquad_{preset}_open_loop_euler.png", caption=cap,
        ),
        plotting.plot_timeseries(
            traj.t, {f"alpha_{i + 1}": alpha[:, i] for i in range(4)}, "tilt angle [rad]",
            "Open loop: tilt angles", out / f"tiltquad_{preset}_open_loop_tilt.png", caption=cap,
        ),
        plotting.plot_trajectory_3d(p, R, "Open loop: trajectory", out / f"tiltquad_{preset}_open_loop_3d.png"),
    ]  # fmt: skip
    return {
        "final_position": p[-1].tolist(),
        "final_euler_zyx": euler[-1].tolist(),
        "final_tilt": alpha[-1].tolist(),
        "figures": [str(f) for f in figs],
    }

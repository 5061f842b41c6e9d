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

Time discretisation (the env, :class:`TiltQuadDFL` and :func:`baselines.report.tiltquad.simulate_zoh`): at
each control instant t_k the law is evaluated at the measured state and the controller's ``w_k``; the plant
gets ``(w_k + ½dt·ẇ_k, w_α,k)`` held over the period (zero-order hold of the MEAN of the integrator's ramp,
see :func:`hold_w`) and then ``w_{k+1} = w_k + dt·ẇ_k`` (forward Euler on the controller's integrator). The hold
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
unscaled pseudo-inverse and a mean (or first-order) hold of w.
:func:`baselines.report.tiltquad.simulate_continuous` instead integrates ``(x, w)`` together with RK4 (the law
evaluated at every RK4 stage), the report's Simulink set-up, where the errors decay to 2.5e−11 m / 2e−8 rad by
30 s at 1 ms (the review's figure; measured 2.64e−11 m / 2.59e−8 rad on both presets).

This module holds the controller only (gains, law, policy); the report's closed-loop runs, open-loop run and
figures are in :mod:`baselines.report.tiltquad`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import BaselinePolicy
from rwvtol_gym.spatial import attitude_error, hat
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
    return Gains(
        position=cubic_coefficients(position_poles, "position_poles"),
        attitude=cubic_coefficients(attitude_poles, "attitude_poles"),
        null_space=null_space,
    )


def cubic_coefficients(poles: np.ndarray, name: str = "poles") -> tuple[float, float, float]:
    """``(c2, c1, c0)`` of ``s³ + c2 s² + c1 s + c0 = Π (s − λ_i)``: the gains that place three poles.

    Raises:
        ValueError: Naming ``name``, unless ``poles`` are three poles in the open left half plane closed under
            complex conjugation.
    """
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (3,) or not np.all(poles.real < 0.0):
        raise ValueError(f"{name} must be three poles with negative real part, got {poles}")
    coeffs = np.poly(poles)
    if np.max(np.abs(coeffs.imag)) > 1e-9 * np.max(np.abs(coeffs)):
        raise ValueError(f"{name} must be closed under complex conjugation, got {poles}")
    c2, c1, c0 = (float(c) for c in coeffs.real[1:])
    return c2, c1, c0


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

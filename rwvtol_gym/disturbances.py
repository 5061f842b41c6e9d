"""Disturbances and model mismatch: wind and gusts, impulses, parameter randomisation, sensor noise, lag.

Every env takes ``disturbances=`` — a :class:`Disturbances`, a dict of its fields, or the name of one of the
:data:`CONDITIONS` of the robustness benchmark. Everything is off by default, and an env whose options are all
zero runs exactly the nominal code path (same observations and rewards, bit for bit). Every random quantity
is drawn from the episode's own ``np.random.Generator`` (the env's ``np_random``; one per row of a VectorEnv),
in a fixed order, so an episode is reproducible from its seed and row ``i`` of a VectorEnv equals a single env
with the same seed.

Models (all documented choices, none measured on hardware):

- **Wind** ``w = w̄ + w_g`` (world frame, m/s): a constant part ``w̄`` (optionally turned to a random heading
  per episode) plus Dryden gusts ``w_g``. The air acts through a body drag on the relative air velocity
  ``v_r = v − w``:

  * multirotors (Hexacopter, TiltQuad): quadratic drag ``F = −½ ρ C_dA ‖v_r‖ v_r`` at the CoM (no moment),
    ``C_dA`` = ``drag_area`` or the vehicle default of :data:`DEFAULT_DRAG_AREA`;
  * helicopter: its own momentum drag ``−Q v`` (body frame, acting at ``r_Q = (0, 0, drag_height)``) becomes
    ``−Q (v − Rᵀw)``: the extra body force ``Q Rᵀw`` (a world force ``Q w``) and its moment
    ``r_Q × (Q Rᵀw)`` about the CoM.

  The drag is computed at the start of each control period and held over it (the vehicles' ``external``
  wrench is held): the drag time constant ``m/(ρ C_dA ‖v_r‖)`` is seconds, the period 10 ms. The nominal
  model has no body drag, so the drag is switched on only when wind or gusts are.
- **Dryden gusts** (MIL-F-8785C; MIL-HDBK-1797 §B.5.6): a frozen turbulence field advected past the vehicle at
  ``V = max(‖w̄‖, gust_min_airspeed)`` (a hovering vehicle sees the field move with the mean wind). In the
  mean-wind axes (u along ``w̄``, v horizontal across, w up), driven by unit-intensity white noise::

      H_u(s) = σ_u √(2 L_u/V) / (1 + (L_u/V) s)
      H_v(s) = σ_v √(L_v/V) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)²          (H_w: the same with σ_w, L_w)

  (MIL-HDBK-1797 writes the gains as ``σ√(2L/(πV))`` and ``σ√(L/(πV))`` for white noise of spectral density
  π; the variances are the same.) Stationary variances ``σ_u², σ_v², σ_w²``; autocorrelations
  ``ρ_u(τ) = exp(−Vτ/L_u)`` and ``ρ_v(τ) = (1 − Vτ/(2L_v)) exp(−Vτ/L_v)``. The filters are discretised
  EXACTLY at the control period (state transition ``e^{AΔt}`` and the noise covariance of the integral, Van
  Loan's method), started from their stationary distribution at reset. :func:`dryden_low_altitude` gives the
  MIL-HDBK-1797 low-altitude intensities and scales (altitude h < 1000 ft).
- **Impulses**: Poisson arrivals at ``impulse_rate`` (1/s, one at a time); each holds a force of magnitude
  ``impulse_force`` (N, world frame, uniformly random direction) and a torque ``impulse_torque`` (N·m, body
  frame, random direction) for ``impulse_duration`` (s, rounded to whole control periods, at least one).
- **Parameter randomisation** per episode: each listed parameter is multiplied by an independent factor
  ``U(1 − r, 1 + r)`` with ``r`` its ``*_range`` (mass; the three principal inertias, redrawn until the
  triangle inequality holds when the preset satisfies it; thrust coefficient; rotor drag coefficient, for the
  helicopter its momentum-drag coefficient Q; arm length). The controller is not told: ``env.params`` stays the
  NOMINAL preset (what the baselines read, and what maps commands to model inputs, e.g. a thrust command to the
  tail-rotor thrust), while the simulation integrates each episode's randomised ``Params``
  (:attr:`DisturbanceProcess.true_params`). Parameters a vehicle lacks are left alone.
- **Sensor noise**: Gaussian, independent per step: position (m) and velocity (m/s) per axis, attitude as a
  random rotation ``R ← R·exp(S(n))``, ``n ~ N(0, σ_R² I₃)`` (rad, body axes; ``rotation`` and
  ``attitude_error`` blocks stay consistent), body rates (rad/s) per axis. Reward, termination and the
  evaluation metrics use the true state.
- **Observation delay**: the policy sees the observation of ``observation_delay`` control steps ago (the reset
  observation repeated at the start of an episode).
- **Actuator lag**: a first-order lag ``τ ċ = c_cmd − c`` on the physical command (every entry: rotor speeds,
  thrusts, flapping angles, tilt rates), discretised exactly for a command held over the control period,
  ``c ← c + (1 − e^{−Δt/τ})(c_cmd − c)``, starting at the hover trim. The hexacopter's motor lag
  (``Params.motor_time_constant``, rotor speeds as states) stays a vehicle parameter; the TiltQuad's tilt-rate
  limit is the bound of its command (:func:`rwvtol_gym.vehicles.tiltquad.command_bounds`), which the lag
  keeps (a lagged command stays inside the bounds).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import scipy.linalg

#: Assumed C_d·A (m²) of the multirotor frames for the wind drag (order of magnitude of a 0.5 m frame with
#: C_d ≈ 1; not measured). The helicopter uses its momentum drag Q instead.
DEFAULT_DRAG_AREA = {"Hexacopter": 0.05, "TiltQuad": 0.05}

#: Parameter groups of the randomisation: option → Params fields it scales (those a vehicle has).
RANDOMISED_FIELDS = {
    "mass_range": ("mass",),
    "inertia_range": ("inertia_xx", "inertia_yy", "inertia_zz"),
    "thrust_coefficient_range": ("thrust_coefficient",),
    "drag_coefficient_range": ("drag_coefficient", "momentum_drag"),
    "arm_length_range": ("arm_length",),
}

_FT = 0.3048  # m per foot


def _is_real(value: Any) -> bool:
    """Whether ``value`` is a real scalar number: Python or NumPy, not a bool, string or complex."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


def dryden_low_altitude(altitude: float, wind_speed_20ft: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """MIL-HDBK-1797 low-altitude (h < 1000 ft) Dryden intensities and length scales.

    ``L_w = h``, ``L_u = L_v = h/(0.177 + 0.000823 h)^1.2`` and ``σ_w = 0.1 W₂₀``,
    ``σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4`` with h in feet (W₂₀: wind speed at 20 ft; 15 kt ≈ 7.7 m/s is
    "light", 30 kt "moderate", 45 kt "severe").

    Args:
        altitude: Height above ground (m), in (0, 304.8).
        wind_speed_20ft: W₂₀ (m/s), >= 0.

    Returns:
        ``((σ_u, σ_v, σ_w) m/s, (L_u, L_v, L_w) m)``.
    """
    if not 0.0 < altitude < 1000.0 * _FT:
        raise ValueError(f"altitude must be in (0, 304.8) m (the low-altitude model), got {altitude}")
    if not wind_speed_20ft >= 0.0:
        raise ValueError(f"wind_speed_20ft must be >= 0, got {wind_speed_20ft}")
    h = altitude / _FT
    base = 0.177 + 0.000823 * h
    sigma_w = 0.1 * wind_speed_20ft
    sigma_uv = sigma_w / base**0.4
    L_uv = h / base**1.2 * _FT
    return (sigma_uv, sigma_uv, sigma_w), (L_uv, L_uv, altitude)


@dataclass(frozen=True)
class Disturbances:
    """Disturbance and mismatch options (all off by default; see the module docstring for the models)."""

    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)  # w̄, constant wind, world frame, m/s
    wind_random_heading: bool = False  # turn w̄'s horizontal part to a uniform random heading per episode
    gust_intensity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # (σ_u, σ_v, σ_w), m/s; 0: no gusts
    gust_length_scale: tuple[float, float, float] = (67.3, 67.3, 10.0)  # (L_u, L_v, L_w), m (h = 10 m)
    gust_min_airspeed: float = 1.0  # floor of the advection speed V, m/s
    drag_area: float | None = None  # C_d·A, m² (multirotors); None: DEFAULT_DRAG_AREA
    air_density: float = 1.225  # ρ of the drag, kg/m³
    impulse_rate: float = 0.0  # Poisson arrival rate, 1/s
    impulse_force: float = 0.0  # force magnitude, N (world frame, random direction)
    impulse_torque: float = 0.0  # torque magnitude, N·m (body frame, random direction)
    impulse_duration: float = 0.1  # s
    mass_range: float = 0.0  # relative half-width r of U(1 − r, 1 + r), in [0, 0.5]
    inertia_range: float = 0.0  # per principal inertia
    thrust_coefficient_range: float = 0.0
    drag_coefficient_range: float = 0.0  # rotor drag coefficient; helicopter: momentum drag Q
    arm_length_range: float = 0.0
    noise_position: float = 0.0  # σ, m
    noise_velocity: float = 0.0  # σ, m/s
    noise_attitude: float = 0.0  # σ of the rotation-vector noise, rad
    noise_body_rates: float = 0.0  # σ, rad/s
    observation_delay: int = 0  # control steps, in [0, 100]
    actuator_time_constant: float = 0.0  # τ of the first-order command lag, s; 0: none

    def __post_init__(self) -> None:
        for name in ("wind", "gust_intensity", "gust_length_scale"):
            value = getattr(self, name)
            try:
                arr = np.asarray(value)
            except (TypeError, ValueError):
                raise ValueError(f"disturbances.{name} must be 3 finite numbers, got {value!r}") from None
            # Real numbers only: a float conversion would parse strings and drop imaginary parts.
            if arr.dtype.kind not in "iuf" or arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"disturbances.{name} must be 3 finite numbers, got {value!r}")
            object.__setattr__(self, name, tuple(float(v) for v in arr))
        if not all(s >= 0.0 for s in self.gust_intensity):
            raise ValueError(f"disturbances.gust_intensity must be >= 0 per axis (m/s), got {self.gust_intensity}")
        if not all(s > 0.0 for s in self.gust_length_scale):
            raise ValueError(f"disturbances.gust_length_scale must be > 0 per axis (m), got {self.gust_length_scale}")
        if not isinstance(self.wind_random_heading, bool | np.bool_):
            raise ValueError(f"disturbances.wind_random_heading must be a bool, got {self.wind_random_heading!r}")
        checks = {
            "gust_min_airspeed": (0.0, math.inf, False, "> 0 (m/s)"),
            "air_density": (0.0, math.inf, False, "> 0 (kg/m³)"),
            "impulse_rate": (0.0, math.inf, True, ">= 0 (1/s)"),
            "impulse_force": (0.0, math.inf, True, ">= 0 (N)"),
            "impulse_torque": (0.0, math.inf, True, ">= 0 (N·m)"),
            "impulse_duration": (0.0, math.inf, False, "> 0 (s)"),
            "noise_position": (0.0, math.inf, True, ">= 0 (m)"),
            "noise_velocity": (0.0, math.inf, True, ">= 0 (m/s)"),
            "noise_attitude": (0.0, math.inf, True, ">= 0 (rad)"),
            "noise_body_rates": (0.0, math.inf, True, ">= 0 (rad/s)"),
            "actuator_time_constant": (0.0, math.inf, True, ">= 0 (s)"),
        }
        for name in RANDOMISED_FIELDS:
            checks[name] = (0.0, 0.5, True, "in [0, 0.5] (relative half-width)")
        for name, (low, high, closed, allowed) in checks.items():
            value = getattr(self, name)
            ok = _is_real(value) and math.isfinite(value) and (value >= low if closed else value > low)
            if not (ok and value <= high):
                raise ValueError(f"disturbances.{name} must be {allowed}, got {value!r}")
        # The same real-number test as the other options (a NumPy scalar such as np.float32(0.1) is one).
        if self.drag_area is not None and not (
            _is_real(self.drag_area) and math.isfinite(self.drag_area) and self.drag_area >= 0.0
        ):
            raise ValueError(f"disturbances.drag_area must be >= 0 (m²) or None, got {self.drag_area!r}")
        delay = self.observation_delay
        if isinstance(delay, bool) or not isinstance(delay, int | np.integer) or not 0 <= delay <= 100:
            raise ValueError(f"disturbances.observation_delay must be an integer in [0, 100] (steps), got {delay!r}")

    # ----- which parts are on -----------------------------------------------------------------------------
    @property
    def has_gusts(self) -> bool:
        return any(s > 0.0 for s in self.gust_intensity)

    @property
    def has_wind(self) -> bool:
        return any(w != 0.0 for w in self.wind) or self.has_gusts

    @property
    def has_impulses(self) -> bool:
        return self.impulse_rate > 0.0

    @property
    def has_randomisation(self) -> bool:
        return any(getattr(self, name) > 0.0 for name in RANDOMISED_FIELDS)

    @property
    def has_noise(self) -> bool:
        return any(
            s > 0.0 for s in (self.noise_position, self.noise_velocity, self.noise_attitude, self.noise_body_rates)
        )

    @property
    def has_lag(self) -> bool:
        return self.actuator_time_constant > 0.0

    @property
    def acts_during_steps(self) -> bool:
        """Whether an option acts at every step (wind, gusts, impulses, lag, noise, delay).

        Parameter randomisation alone acts at reset only (each episode's parameters), so such an env keeps the
        one-call fused step, with one parameter vector per row.
        """
        return (
            self.has_wind or self.has_impulses or self.has_noise or self.has_lag or self.observation_delay > 0
        )  # fmt: skip

    @property
    def active(self) -> bool:
        """Whether any option is on (otherwise the env runs its nominal code path)."""
        return (
            self.has_wind or self.has_impulses or self.has_randomisation or self.has_noise or self.has_lag
            or self.observation_delay > 0
        )  # fmt: skip


_LIGHT_SIGMA, _LIGHT_L = dryden_low_altitude(10.0, 15.0 * 0.514444)

#: The named conditions of the robustness benchmark (``disturbances="wind"`` etc.); ``all`` (added below) is
#: every one of them at once.
CONDITIONS: dict[str, Disturbances] = {
    "nominal": Disturbances(),
    # 3 m/s constant wind from a random horizontal direction.
    "wind": Disturbances(wind=(3.0, 0.0, 0.0), wind_random_heading=True),
    # The same mean wind plus light Dryden turbulence at 10 m (W20 = 15 kt: σ_u = σ_v ≈ 1.46 m/s,
    # σ_w ≈ 0.77 m/s, L_u = L_v ≈ 67 m, L_w = 10 m).
    "gusts": Disturbances(
        wind=(3.0, 0.0, 0.0), wind_random_heading=True, gust_intensity=_LIGHT_SIGMA, gust_length_scale=_LIGHT_L
    ),
    # Pushes: on average one every 2 s, 5 N (world frame) and 0.1 N·m (body frame) for 0.1 s, random directions
    # (a Δv of 0.33 m/s on the 1.5 kg hexacopter, 0.06 m/s on the 8.2 kg helicopter).
    "impulses": Disturbances(impulse_rate=0.5, impulse_force=5.0, impulse_torque=0.1, impulse_duration=0.1),
    # ±20 % on mass, inertias, thrust and drag coefficients and arm length.
    "mismatch": Disturbances(
        mass_range=0.2,
        inertia_range=0.2,
        thrust_coefficient_range=0.2,
        drag_coefficient_range=0.2,
        arm_length_range=0.2,
    ),  # fmt: skip
    # Sensor noise: 5 cm, 0.1 m/s, 0.02 rad, 0.05 rad/s (1σ).
    "noise": Disturbances(noise_position=0.05, noise_velocity=0.1, noise_attitude=0.02, noise_body_rates=0.05),
    # Observation delay of 2 control steps (20 ms: a typical estimator and radio-link latency).
    "delay": Disturbances(observation_delay=2),
    # First-order actuator lag of 50 ms on every command entry.
    "lag": Disturbances(actuator_time_constant=0.05),
}

CONDITIONS["all"] = dataclasses.replace(
    CONDITIONS["gusts"],
    **{
        f.name: getattr(CONDITIONS[name], f.name)
        for name in ("impulses", "mismatch", "noise", "delay", "lag")
        for f in fields(Disturbances)
        if getattr(CONDITIONS[name], f.name) != f.default
    },
)


def resolve(disturbances: Disturbances | dict | str | None) -> Disturbances:
    """A :class:`Disturbances` from itself, a dict of its fields, a condition name, or ``None`` (off)."""
    if disturbances is None:
        return Disturbances()
    if isinstance(disturbances, Disturbances):
        return disturbances
    if isinstance(disturbances, str):
        if disturbances not in CONDITIONS:
            raise ValueError(f"disturbances: unknown condition {disturbances!r}; known: {sorted(CONDITIONS)}")
        return CONDITIONS[disturbances]
    if isinstance(disturbances, dict):
        allowed = {f.name for f in fields(Disturbances)}
        unknown = set(disturbances) - allowed
        if unknown:
            raise ValueError(f"unknown disturbances key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
        return Disturbances(**{k: tuple(v) if isinstance(v, list) else v for k, v in disturbances.items()})
    raise ValueError(
        f"disturbances must be a Disturbances, a dict of its fields, a condition name {sorted(CONDITIONS)} or "
        f"None, got {type(disturbances).__name__}"
    )


# ----------------------------------------------------------------------------------------------------------------
class DrydenFilter:
    """The three Dryden shaping filters as one linear system, discretised exactly at ``dt``.

    State ``x`` (5,): u-filter (1), v-filter (2), w-filter (2); the gust in mean-wind axes is ``C x``.

    Args:
        intensity: (σ_u, σ_v, σ_w) (m/s).
        length_scale: (L_u, L_v, L_w) (m).
        airspeed: Advection speed V (m/s).
        dt: Sampling period (s).
    """

    def __init__(self, intensity: Any, length_scale: Any, airspeed: float, dt: float) -> None:
        s_u, s_v, s_w = (float(v) for v in intensity)
        T_u, T_v, T_w = (float(L) / airspeed for L in length_scale)
        A = np.zeros((5, 5))
        B = np.zeros((5, 3))
        C = np.zeros((3, 5))
        # u: ẋ = −x/T + n, y = σ√(2T)/T · x   (= σ√(2L/V)/(1 + T s)).
        A[0, 0], B[0, 0], C[0, 0] = -1.0 / T_u, 1.0, s_u * math.sqrt(2.0 * T_u) / T_u
        # v, w: controllable canonical form of K(1 + √3 T s)/(T² s² + 2 T s + 1), K = σ√T.
        for k, (s, T) in enumerate(((s_v, T_v), (s_w, T_w))):
            i = 1 + 2 * k
            A[i, i + 1] = 1.0
            A[i + 1, i], A[i + 1, i + 1] = -1.0 / T**2, -2.0 / T
            B[i + 1, 1 + k] = 1.0
            K = s * math.sqrt(T)
            C[1 + k, i], C[1 + k, i + 1] = K / T**2, K * math.sqrt(3.0) / T
        self.A, self.B, self.C = A, B, C
        # Van Loan: expm([[−A, BBᵀ], [0, Aᵀ]] dt) = [[·, Φ⁻¹Q_d], [0, Φᵀ]].
        n = 5
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
        E = scipy.linalg.expm(M * dt)
        self.transition = E[n:, n:].T
        Qd = self.transition @ E[:n, n:]
        self.noise_cov = 0.5 * (Qd + Qd.T)
        self.noise_chol = np.linalg.cholesky(self.noise_cov + 1e-300 * np.eye(n))
        P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
        self.stationary_cov = 0.5 * (P + P.T)
        self.stationary_chol = np.linalg.cholesky(self.stationary_cov)

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """A filter state from the stationary distribution."""
        return self.stationary_chol @ rng.standard_normal(5)

    def step(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The filter state one period later."""
        return self.step_rows(np.asarray(x)[None], rng.standard_normal(5)[None])[0]

    def step_rows(self, x: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """Filter states ``(N, 5)`` one period later, driven by unit white-noise draws ``noise`` ``(N, 5)``.

        ``Φ x + L n`` as a stack of matrix-vector products: NumPy computes each row as the one-row product
        ``Φ @ x_i`` (a gemv per row; a test checks it), so a row does not depend on the batch size.
        """
        return (np.matmul(self.transition, x[..., None]) + np.matmul(self.noise_chol, noise[..., None]))[..., 0]

    def output(self, x: np.ndarray) -> np.ndarray:
        """The gust (u, v, w) in mean-wind axes (m/s), ``(..., 3)``."""
        # An elementwise product and sum, not ``x @ C.T``: BLAS picks gemv or gemm by the batch size and
        # rounds differently, and a VectorEnv row must equal the single env bit for bit.
        return np.sum(self.C * np.asarray(x)[..., None, :], axis=-1)


def _rotvec_to_rot(n: np.ndarray) -> np.ndarray:
    """``exp(S(n))`` of rotation vectors ``(N, 3)`` (Rodrigues), ``(N, 3, 3)``."""
    theta = np.linalg.norm(n, axis=-1)
    safe = np.where(theta > 0.0, theta, 1.0)
    k = n / safe[:, None]
    K = np.zeros(n.shape[:-1] + (3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    s, c = np.sin(theta)[:, None, None], (1.0 - np.cos(theta))[:, None, None]
    return np.eye(3) + s * K + c * (K @ K)


def randomise_params(params: Any, options: Disturbances, rng: np.random.Generator) -> Any:
    """One draw of randomised ``Params`` (see the module docstring); ``params`` itself when nothing is on."""
    changes: dict[str, float] = {}
    names = {f.name for f in fields(params)}
    for option, group in RANDOMISED_FIELDS.items():
        r = getattr(options, option)
        if r <= 0.0:
            continue
        present = [f for f in group if f in names]
        if option == "inertia_range" and present:
            inertia0 = np.array([getattr(params, f) for f in present])
            triangle = len(inertia0) == 3 and _triangle(inertia0)
            for _ in range(1000):
                scaled = inertia0 * rng.uniform(1.0 - r, 1.0 + r, size=len(inertia0))
                if not triangle or _triangle(scaled):
                    break
            changes.update(zip(present, (float(v) for v in scaled), strict=True))
            continue
        for f in present:
            value = getattr(params, f)
            if f == "momentum_drag" and value is None:
                value = params.Q  # momentum theory at the nominal weight
            changes[f] = float(value) * float(rng.uniform(1.0 - r, 1.0 + r))
    return dataclasses.replace(params, **changes) if changes else params


def _triangle(inertia: np.ndarray) -> bool:
    a, b, c = inertia
    return bool(a + b >= c and b + c >= a and a + c >= b)


class DisturbanceProcess:
    """The per-row state of the disturbances of a :class:`~rwvtol_gym.envs.core.RotorcraftSim` batch.

    Args:
        options: The options (must be :attr:`Disturbances.active`).
        vehicle_name: ``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``.
        params: The nominal ``Params``.
        num_envs: Rows N.
        control_dt: Control period (s).
        trim_command: The hover-trim physical command (start of the lag filter).
    """

    def __init__(
        self,
        options: Disturbances,
        vehicle_name: str,
        params: Any,
        num_envs: int,
        control_dt: float,
        trim_command: np.ndarray,
    ) -> None:
        self.options = options
        self.vehicle_name = vehicle_name
        self.nominal_params = params
        self.n = num_envs
        self.dt = control_dt
        self.true_params: list[Any] = [params] * num_envs
        # The helicopter's momentum drag Q and its height, per row (its wind wrench, batched; see external).
        self.momentum_drag = np.full(num_envs, params.Q if vehicle_name == "Helicopter" else 0.0)
        self.drag_height = np.full(num_envs, getattr(params, "drag_height", 0.0))
        self.mean_wind = np.zeros((num_envs, 3))
        self.heading = np.zeros(num_envs)
        self.wind = np.zeros((num_envs, 3))  # total wind applied in the current period
        self.speed = float(np.linalg.norm(options.wind))
        airspeed = max(self.speed, options.gust_min_airspeed)
        self.dryden = (
            DrydenFilter(options.gust_intensity, options.gust_length_scale, airspeed, control_dt)
            if options.has_gusts
            else None
        )
        self.gust_state = np.zeros((num_envs, 5))
        self.impulse_wrench = np.zeros((num_envs, 6))
        self.impulse_left = np.zeros(num_envs, dtype=np.int64)
        self.impulse_steps = max(1, int(round(options.impulse_duration / control_dt)))
        self.impulse_probability = -math.expm1(-options.impulse_rate * control_dt)
        self.drag_area = (
            options.drag_area if options.drag_area is not None else DEFAULT_DRAG_AREA.get(vehicle_name, 0.0)
        )
        self.trim_command = np.asarray(trim_command, dtype=float)
        self.applied_command = np.repeat(self.trim_command[None], num_envs, axis=0)
        self.lag_gain = -math.expm1(-control_dt / options.actuator_time_constant) if options.has_lag else 1.0
        self.rngs: list[np.random.Generator | None] = [None] * num_envs
        self.delay = options.observation_delay
        self.obs_buffer: np.ndarray | None = None  # (N, delay + 1, obs_size), oldest first
        self.obs_out: np.ndarray | None = None  # what the policy sees now, (N, obs_size)

    # ------------------------------------------------------------------------------------------------------
    def reset_rows(self, rows: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """New episodes for ``rows``: draws, in order, the parameters, the wind heading, the gust state."""
        o = self.options
        for row, rng in zip(rows, rngs, strict=True):
            self.rngs[row] = rng
            if o.has_randomisation:
                self.true_params[row] = randomise_params(self.nominal_params, o, rng)
                if self.vehicle_name == "Helicopter":
                    self.momentum_drag[row] = self.true_params[row].Q
                    self.drag_height[row] = self.true_params[row].drag_height
            w = np.asarray(o.wind, dtype=float)
            heading = rng.uniform(-math.pi, math.pi) if o.wind_random_heading else 0.0
            c, s = math.cos(heading), math.sin(heading)
            self.heading[row] = math.atan2(w[1], w[0]) + heading if np.any(w[:2] != 0.0) else heading
            self.mean_wind[row] = (c * w[0] - s * w[1], s * w[0] + c * w[1], w[2])
            if self.dryden is not None:
                self.gust_state[row] = self.dryden.initial(rng)
        self.impulse_wrench[rows] = 0.0
        self.impulse_left[rows] = 0
        self.applied_command[rows] = self.trim_command
        self._update_wind(rows)

    def _update_wind(self, rows: np.ndarray) -> None:
        wind = self.mean_wind[rows].copy()
        if self.dryden is not None:
            g = self.dryden.output(self.gust_state[rows])  # (u, v, w) in mean-wind axes
            c, s = np.cos(self.heading[rows]), np.sin(self.heading[rows])
            wind[:, 0] += c * g[:, 0] - s * g[:, 1]
            wind[:, 1] += s * g[:, 0] + c * g[:, 1]
            wind[:, 2] += g[:, 2]
        self.wind[rows] = wind

    # ------------------------------------------------------------------------------------------------------
    def command(self, command: np.ndarray, live: np.ndarray) -> np.ndarray:
        """The physical command the actuators deliver this period (the lag filter advances on ``live`` rows)."""
        if not self.options.has_lag:
            return command
        new = self.applied_command + self.lag_gain * (command - self.applied_command)
        self.applied_command[live] = new[live]
        return new

    def external(self, kin: np.ndarray, live: np.ndarray) -> np.ndarray | None:
        """External wrench ``(N, 6)`` (world force, body torque) for this period, or ``None``.

        Draws the impulse arrivals of the ``live`` rows (a frozen row of a VectorEnv draws nothing).
        """
        o = self.options
        if not (o.has_wind or o.has_impulses):
            return None
        e = np.zeros((self.n, 6))
        if o.has_wind:
            v = kin[:, 3:6]
            if self.vehicle_name == "Helicopter":
                # Q Rᵀw per row (a stack of one-row products, as the row alone computes it) and r_Q × (Q Rᵀw).
                R = kin[:, 6:15].reshape(-1, 3, 3)
                Q, d = self.momentum_drag[:, None], self.drag_height
                f_body = Q * np.matmul(R.transpose(0, 2, 1), self.wind[:, :, None])[..., 0]
                e[:, :3] = Q * self.wind
                e[:, 3] = -d * f_body[:, 1]
                e[:, 4] = d * f_body[:, 0]
            else:
                v_rel = v - self.wind
                speed = np.linalg.norm(v_rel, axis=-1, keepdims=True)
                e[:, :3] = -0.5 * o.air_density * self.drag_area * speed * v_rel
        if o.has_impulses:
            # Each idle live row draws its arrival, then (on an arrival) its directions: per row the same
            # order of draws from its own generator as a row alone.
            idle = np.flatnonzero(live & (self.impulse_left == 0))
            self.impulse_wrench[idle] = 0.0
            arrival = np.array([self.rngs[i].random() for i in idle]) < self.impulse_probability
            for i in idle[arrival]:
                d = self.rngs[i].standard_normal(6)
                f, t = d[:3], d[3:]
                self.impulse_wrench[i, :3] = o.impulse_force * f / max(np.linalg.norm(f), 1e-12)
                self.impulse_wrench[i, 3:] = o.impulse_torque * t / max(np.linalg.norm(t), 1e-12)
                self.impulse_left[i] = self.impulse_steps
            on = self.impulse_left > 0
            e[on] += self.impulse_wrench[on]
            self.impulse_left[live & on] -= 1
        return e

    def advance(self, live: np.ndarray) -> None:
        """Advance the gust filters of the ``live`` rows by one period (after the physics step)."""
        if self.dryden is None:
            return
        rows = np.flatnonzero(live)
        if rows.size:
            noise = np.stack([self.rngs[i].standard_normal(5) for i in rows])
            self.gust_state[rows] = self.dryden.step_rows(self.gust_state[rows], noise)
        self._update_wind(rows)

    # ------------------------------------------------------------------------------------------------------
    @property
    def corrupts_observations(self) -> bool:
        return self.options.has_noise or self.delay > 0

    def noisy_kinematics(self, kin: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Kinematics rows ``(p, ṗ, R, ω)`` with sensor noise (drawn for ``rows`` only; others unchanged)."""
        o = self.options
        out = kin.copy()
        if not o.has_noise or rows.size == 0:
            return out
        n = np.stack([self.rngs[i].standard_normal(12) for i in rows])
        out[rows, 0:3] += o.noise_position * n[:, 0:3]
        out[rows, 3:6] += o.noise_velocity * n[:, 3:6]
        if o.noise_attitude > 0.0:
            R = kin[rows, 6:15].reshape(-1, 3, 3) @ _rotvec_to_rot(o.noise_attitude * n[:, 6:9])
            out[rows, 6:15] = R.reshape(-1, 9)
        out[rows, 15:18] += o.noise_body_rates * n[:, 9:12]
        return out

    def push_observation(self, obs: np.ndarray, rows: np.ndarray, reset: bool) -> None:
        """Record the (noisy) observation of ``rows``; a reset fills the delay line with it."""
        if self.obs_buffer is None:
            self.obs_buffer = np.zeros((self.n, self.delay + 1, obs.shape[-1]), dtype=np.float32)
            self.obs_out = np.zeros((self.n, obs.shape[-1]), dtype=np.float32)
        if reset:
            self.obs_buffer[rows] = obs[rows, None, :]
        else:
            self.obs_buffer[rows, :-1] = self.obs_buffer[rows, 1:]
            self.obs_buffer[rows, -1] = obs[rows]
        self.obs_out[rows] = self.obs_buffer[rows, 0]

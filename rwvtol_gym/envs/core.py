"""The batched simulation core shared by the single env and the VectorEnv.

:class:`RotorcraftSim` steps N vehicles of one kind on one task in lock-step: action map, RK4 sub-steps,
observation, reward and termination, over the batch. A step without per-step disturbances (nominal, or
per-episode parameter randomisation alone) is ONE compiled call (:func:`_control_steps`): per row, the action
clip and map, the vehicle's RK4 sub-steps (its ``_control_row``) on the row's own parameter vector, the
observation, reward and termination; with wind, impulses, lag, noise or delay the RK4 sub-steps are the vehicle
module's ``integrate_rows`` (every row in one call, each on its own parameters) and the rest is one compiled
pass over the rows (:func:`_step_rows`). Both run the same per-row kernels, so a step costs one or a few calls
whatever N is. The Gymnasium classes in :mod:`rwvtol_gym.envs.rotorcraft_env` and :mod:`rwvtol_gym.envs.vector`
are thin shells around it, so a single env is exactly a batch of one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np
from numba import njit, prange

from rwvtol_gym import integrators, spatial
from rwvtol_gym.disturbances import DisturbanceProcess, Disturbances
from rwvtol_gym.integrators import CONTROL_WORK_ROWS, row_kernel, row_loop
from rwvtol_gym.tasks import Reference, Setpoint, Trajectory
from rwvtol_gym.vehicles import helicopter, hexacopter, tiltquad
from rwvtol_gym.vehicles._compiled import KINEMATICS_SIZE
from rwvtol_gym.vehicles.helicopter import _control_row as _helicopter_control_row
from rwvtol_gym.vehicles.hexacopter import _control_row as _hexacopter_control_row
from rwvtol_gym.vehicles.tiltquad import _control_row as _tiltquad_control_row

#: Bound of each axis of the optional position-error integral (m·s): anti-wind-up, and the Box's half-width.
INTEGRAL_LIMIT = 2.0
#: The ``observation_frame`` values (see :class:`RotorcraftSim`).
OBSERVATION_FRAMES = ("world", "setpoint")
#: Observation blocks that are world-frame vectors, turned by ``observation_frame="setpoint"``.
_WORLD_VECTORS = (
    "position_error", "velocity_error", "ref_position", "ref_velocity", "ref_acceleration", "ref_jerk",
)  # fmt: skip
_IDENTITY_ROW = np.eye(3, dtype=np.float32).ravel()
# Termination reasons, in the order they are checked; ``info["termination_reason"]`` holds the name.
TERMINATION_REASONS = ("non_finite_state", "out_of_bounds", "tilt_limit", "divergent_speed", "divergent_rates")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward (see the env docstrings for the formula).

    The tracking term is ``(1 − β)·exp(−cost) + β·exp(−k·cost)`` with
    ``cost = position·‖e_p‖ + attitude·θ + velocity·‖e_v‖ + rates·‖ω − ω_d‖`` (θ the geodesic attitude
    error), β = ``precision`` and k = ``precision_scale``; it is bounded in (0, 1] so that staying alive is
    always worth more than crashing. The cost is linear in the error norms, not quadratic: a quadratic cost is
    flat near the target (exp(−0.1²) = 0.99 against exp(−0.1) = 0.90), so it hardly rewards the last
    decimetre. The wide kernel ``exp(−cost)`` gives a gradient from metres away; the narrow kernel
    ``exp(−k·cost)`` (off with β = 0) separates 1 cm from 5 cm, where the wide one changes by only 4 %. The
    effort and smoothness terms are small penalties on the action; a termination costs ``termination``.
    ``tilt`` (vehicles with tilting rotors only) costs the tilt angles: ``tilt·mean((α/α_max)²)``, α_max the
    tilt stop. A tilt at its stop has lost half its authority (the stop blocks one direction); and an
    over-actuated vehicle holds a pose with a family of tilt trims, of which this picks the least tilted.
    """

    position: float = 1.0  # 1/m
    attitude: float = 0.5  # 1/rad
    velocity: float = 0.1  # s/m
    rates: float = 0.05  # s/rad
    effort: float = 0.02  # per mean squared action deviation from trim
    smoothness: float = 0.02  # per mean squared action change
    termination: float = 50.0  # one-off penalty on a termination
    precision: float = 0.0  # share β of the narrow kernel in the tracking term, in [0, 1]
    precision_scale: float = 10.0  # how much narrower the narrow kernel is (k >= 1)
    tilt: float = 0.0  # per mean squared tilt angle as a fraction of the tilt stop (tilting rotors only)

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ValueError(f"reward weight {name!r} must be a real number, got {value!r}")
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"reward weight {name!r} must be finite and >= 0, got {value}")
        if self.precision > 1.0:
            raise ValueError(f"reward weight 'precision' must be in [0, 1], got {self.precision}")
        if self.precision_scale < 1.0:
            raise ValueError(f"reward weight 'precision_scale' must be >= 1, got {self.precision_scale}")


@dataclass(frozen=True)
class InitialStateRanges:
    """Uniform half-widths of the random initial state around its nominal value.

    Attributes:
        position: Half-width per axis (m).
        velocity: Half-width per axis (m/s).
        euler: Half-width per ZYX angle (φ, θ, ψ) (rad).
        body_rates: Half-width per axis (rad/s).
    """

    position: tuple[float, float, float] = (1.0, 1.0, 1.0)
    velocity: tuple[float, float, float] = (0.5, 0.5, 0.5)
    euler: tuple[float, float, float] = (0.3, 0.3, 0.5)
    body_rates: tuple[float, float, float] = (0.3, 0.3, 0.3)


@dataclass(frozen=True)
class NominalState:
    """The nominal (centre) initial state of an episode, before random offsets."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_rates: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Task:
    """What the vehicle must do: a reference and where episodes start.

    Attributes:
        name: ``"Hover"`` or ``"Track"``.
        trajectory: The reference ``t -> Reference``.
        nominal: Centre of the initial-state distribution (the report's initial condition for ``Track``).
        ranges: Half-widths of the uniform initial-state offsets.
        setpoint_euler_range: For a setpoint task, half-widths of a random desired attitude (ZYX angles, rad)
            drawn per episode (the tilting quadrotor holds tilted poses); zeros for a fixed setpoint.
        setpoint_rotation: For a setpoint task, the desired attitude before the random part (level when
            ``None``; the helicopter's trim attitude, which is not level).
    """

    name: str
    trajectory: Trajectory
    nominal: NominalState = field(default_factory=NominalState)
    ranges: InitialStateRanges = field(default_factory=InitialStateRanges)
    setpoint_euler_range: tuple[float, float, float] = (0.0, 0.0, 0.0)
    setpoint_rotation: np.ndarray | None = None


@dataclass(frozen=True)
class Limits:
    """Termination thresholds: beyond them the episode ends with a reason.

    Attributes:
        position_error: Distance from the reference (m) that counts as leaving the flight volume.
        tilt: Angle between body z and world z (rad) past which the vehicle cannot recover; ``None`` disables.
        speed: Speed (m/s) that counts as divergence.
        body_rates: Body-rate norm (rad/s) that counts as divergence.
    """

    position_error: float = 5.0
    tilt: float | None = np.deg2rad(80.0)
    speed: float = 20.0
    body_rates: float = 30.0


@dataclass(frozen=True)
class VehicleSpec:
    """How an env uses one vehicle module.

    Attributes:
        name: ``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``.
        module: The vehicle module (see :mod:`rwvtol_gym.vehicles`).
        default_params: Preset name used when the env gets no ``params``.
        command_names: Names of the physical command entries (what actions map to), with units.
        extras: Extra observation blocks: name → (function(state, params) -> (N, k), half-width bound).
        limits: Termination thresholds.
        rotor_positions: function(state, params) -> (k, 3) rotor hubs in body axes (m), for rendering.
        command_bounds: function(params) -> (low, high) of the command the actions map to; ``None`` uses
            the vehicle module's full actuator range (``module.command_bounds``).
        action_interfaces: Other action spaces than the actuator commands: name → class(params, control_dt)
            with ``size``, ``trim_action`` and ``command(state, action) -> command`` (e.g.
            :class:`rwvtol_gym.envs.wrench.BodyWrenchActions`); every one compensates gravity.
    """

    name: str
    module: ModuleType
    default_params: str
    command_names: tuple[str, ...]
    extras: dict[str, tuple[Any, float]] = field(default_factory=dict)
    limits: Limits = field(default_factory=Limits)
    rotor_positions: Any = None
    command_bounds: Any = None
    action_interfaces: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _SPECS[self.name] = self

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        # A spec holds a module and functions; pickle it by name (envs must pickle, e.g. for SubprocVecEnv).
        return get_spec, (self.name,)


_SPECS: dict[str, VehicleSpec] = {}


def get_spec(name: str) -> VehicleSpec:
    """The :class:`VehicleSpec` of a vehicle by name, importing its env module if needed."""
    if name not in _SPECS:
        import importlib

        from rwvtol_gym import VEHICLES

        importlib.import_module(VEHICLES[name])
    return _SPECS[name]


# ----------------------------------------------------------------------------------------------------------------
# Input checks shared by the single env, the VectorEnv and the reset options. A rejected input raises before
# anything (state, random generators, disturbance processes) changes.

#: How far an explicit initial attitude may be from a rotation: ``|‖q‖ − 1|`` for a quaternion, the largest
#: entry of ``RᵀR − I`` for a matrix (float32 round trips stay far inside it; a scaled or sheared one does not).
ATTITUDE_TOLERANCE = 1e-6


def _is_real(value: Any) -> bool:
    """Whether ``value`` is a real scalar number (not a bool, string, complex or array)."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


def _real_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float64 array; complex, boolean or non-numeric entries raise (never silently dropped)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # e.g. a ragged nested list
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from exc
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be an array of real numbers, got dtype {arr.dtype} ({value!r})")
    return arr.astype(np.float64)


def check_actions(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Actions as float64 of exactly ``shape``, real and finite (clipping to [-1, 1] happens later).

    Raises:
        ValueError: For a complex or non-numeric action (its imaginary part must not be dropped), the wrong
            shape, or a NaN or infinite entry.
    """
    a = _real_array(action, "action")
    if a.shape != tuple(shape):
        raise ValueError(f"action must have shape {tuple(shape)}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("action must be finite (got NaN or inf)")
    return a


def _check_state(value: Any, vehicle: ModuleType, params: Any, size: int) -> np.ndarray:
    """An explicit initial state, validated and projected (see :meth:`RotorcraftSim.check_reset_options`)."""
    name = "options['initial_state']"
    state = _real_array(value, name)
    if state.shape != (size,):
        raise ValueError(f"{name} must be a state vector of shape ({size},) for these params, got shape {state.shape}")
    if not np.all(np.isfinite(state)):
        raise ValueError(f"{name} must be finite, got NaN or inf at indices {np.flatnonzero(~np.isfinite(state))}")
    # The checks run on the state as given: the projection would turn a zero quaternion into NaN and any
    # matrix into a rotation, hiding the mistake. Huge entries overflow to inf, which fails the checks.
    if hasattr(vehicle, "quaternion"):
        with np.errstate(over="ignore", invalid="ignore"):
            norm = float(np.linalg.norm(vehicle.quaternion(state)))
        if not abs(norm - 1.0) <= ATTITUDE_TOLERANCE:
            raise ValueError(
                f"{name}: the quaternion must have unit norm (within {ATTITUDE_TOLERANCE}), got norm {norm}"
            )
    else:
        R = vehicle.rotation(state)
        with np.errstate(over="ignore", invalid="ignore"):
            off = float(np.max(np.abs(R.T @ R - np.eye(3))))
            det = float(np.linalg.det(R))
        if not (off <= ATTITUDE_TOLERANCE and det > 0.0):
            raise ValueError(
                f"{name}: the attitude R must be a rotation matrix (RᵀR = I within {ATTITUDE_TOLERANCE}, det +1), "
                f"got max |RᵀR − I| = {off:.3g}, det = {det:.6g}"
            )
    if getattr(params, "has_motor_lag", False):
        speeds = vehicle.rotor_speeds(state, params)
        if np.any(speeds < 0.0):
            raise ValueError(f"{name}: the rotor speeds must be >= 0 (rad/s), got {speeds}")
    return vehicle.project(state)


# Observation blocks common to all vehicles: name -> (size, half-width bound of the Box).
def _base_blocks(limits: Limits) -> tuple[list[tuple[str, int, float]], list[tuple[str, int, float]]]:
    """The observation blocks before and after the vehicle's extras: (name, size, half-width of the Box)."""
    big = 1e3
    return [
        ("position_error", 3, limits.position_error * 2.0),
        ("velocity_error", 3, limits.speed * 2.0),
        ("rotation", 9, 1.0),
        ("attitude_error", 3, 1.0),
        ("body_rates", 3, limits.body_rates * 1.5),
    ], [
        ("ref_position", 3, big),
        ("ref_velocity", 3, big),
        ("ref_acceleration", 3, big),
        ("ref_jerk", 3, big),
        ("ref_rotation", 9, 1.0),
        ("ref_body_rates", 3, big),
    ]


def _state_entries(spec: VehicleSpec, params: Any, size: int) -> np.ndarray | None:
    """Indices ``k`` with ``extras(state) == state[..., k]`` for the spec's extra blocks, or ``None``.

    The fused step gathers the extra observation blocks from the state inside the compiled call; that is
    exact only for blocks that ARE state entries (the rotor speeds, the tilt angles). Two probe states of
    distinct entries, one positive and one negative, find each block entry's index and confirm it (a block
    that computes from the state, say ``abs`` or a sum, fails the second probe); a block that is not a
    gather of the state keeps the general path, which calls the block's function.
    """
    probes = np.stack([np.arange(1.0, size + 1.0), -1.7 * np.arange(2.0, size + 2.0)])
    try:
        blocks = [np.asarray(fn(probes, params), dtype=np.float64) for fn, _ in spec.extras.values()]
    except Exception:  # noqa: BLE001 - any failure on a probe state means "not a gather": take the general path
        return None
    if not blocks:
        return np.zeros(0, dtype=np.int64)
    values = np.concatenate(blocks, axis=-1)
    where = {float(v): k for k, v in enumerate(probes[0])}
    if values.shape != (2, values.shape[-1]) or not all(float(v) in where for v in values[0]):
        return None
    index = np.array([where[float(v)] for v in values[0]], dtype=np.int64)
    return index if np.array_equal(values[1], probes[1, index]) else None


def _saturate(error: np.ndarray, limit: float) -> np.ndarray:
    """Rows of ``error`` (float32) scaled down to the norm ``limit`` where longer, their direction kept."""
    norm = np.linalg.norm(error.astype(np.float64), axis=1, keepdims=True)
    saturated = error * np.minimum(1.0, limit / np.maximum(norm, 1e-12))
    bound = np.float32(limit)
    return np.clip(saturated.astype(np.float32), -bound, bound)  # within the Box despite rounding


class RotorcraftSim:
    """N vehicles of one kind on one task, stepped together.

    Args:
        spec: The vehicle.
        task: The task (reference and initial states).
        params: The vehicle's ``Params``.
        num_envs: Batch size N.
        control_hz: Control (action) rate (Hz).
        physics_hz: RK4 rate (Hz); must be an integer multiple of ``control_hz``.
        reward_weights: Reward weights.
        disturbances: Disturbance and mismatch options (:mod:`rwvtol_gym.disturbances`); ``None`` or all-off
            options run the nominal code path.
        integral_observation: Append ``position_error_integral`` (3, m·s) to the observation: the integral
            of the observed position error since reset, clipped to ±``INTEGRAL_LIMIT``. It is the learned
            analogue of a controller's integral action: a memoryless policy cannot remove a steady offset it
            cannot see accumulate. Off by default (the observation is then unchanged, bit for bit).
        position_error_limit: Append ``position_error_saturated`` (3, m): the observed position error
            saturated at this norm (m), its direction kept, as a cascade controller saturates its outer loop;
            the integral (above) then integrates it. An actor that sees it instead of the raw error
            (:class:`rwvtol_gym.actor_critic.PrivilegedCriticPolicy`) acts from farther away as it would this far
            off, while its critic still sees the distance. ``None`` (the default) appends nothing.
        attitude_error_limit: Append ``attitude_error_saturated`` (3, rad), after the blocks above: the observed
            attitude error saturated at this norm (rad), so that its last milliradians are not a tiny fraction
            of an input normalised over initial errors of tenths of a radian. ``None`` (the default) appends
            nothing.
        action_interface: ``"vehicle"`` (the default): actions are the actuator commands. Or one of the
            spec's ``action_interfaces`` (TiltQuad: ``"wrench"`` or ``"wrench_prioritised"``,
            :mod:`rwvtol_gym.envs.wrench`), mapped to the actuator command before each step; :attr:`action_size`
            and :attr:`trim_action` are then the interface's, and ``action_to_command`` / ``command_to_action``
            stay the actuator map.
        observation_frame: ``"world"`` (the default), or ``"setpoint"``: the world-frame vectors
            (position and velocity errors, the reference's position and derivatives) turned into the
            setpoint attitude's axes (``R_dᵀ·``), the attitude observed as ``R_dᵀR`` and ``ref_rotation`` as
            the identity. A random-attitude setpoint is then the level one in the observed coordinates. It
            drops R_d, and gravity's direction with it, so it needs an ``action_interface`` that compensates
            gravity; :meth:`decode_observation` cannot recover world quantities from it.
    """

    def __init__(
        self,
        spec: VehicleSpec,
        task: Task,
        params: Any,
        num_envs: int,
        control_hz: float,
        physics_hz: float,
        reward_weights: RewardWeights,
        disturbances: Disturbances | None = None,
        integral_observation: bool = False,
        position_error_limit: float | None = None,
        attitude_error_limit: float | None = None,
        action_interface: str = "vehicle",
        observation_frame: str = "world",
    ) -> None:
        interfaces = ("vehicle", *spec.action_interfaces)
        if not isinstance(action_interface, str) or action_interface not in interfaces:
            raise ValueError(f"action_interface must be one of {list(interfaces)} for {spec.name}, "
                             f"got {action_interface!r}")  # fmt: skip
        if not isinstance(observation_frame, str) or observation_frame not in OBSERVATION_FRAMES:
            raise ValueError(f"observation_frame must be one of {list(OBSERVATION_FRAMES)}, got {observation_frame!r}")
        if observation_frame == "setpoint" and action_interface == "vehicle":
            raise ValueError(
                "observation_frame='setpoint' hides gravity's direction from the policy, so it needs an "
                f"action_interface that compensates gravity (one of {list(interfaces[1:])}); got 'vehicle'"
            )
        if not isinstance(integral_observation, (bool, np.bool_)):
            raise ValueError(f"integral_observation must be True or False, got {integral_observation!r}")
        for name, limit, unit in (
            ("position_error_limit", position_error_limit, "m"),
            ("attitude_error_limit", attitude_error_limit, "rad"),
        ):
            if limit is not None and not (_is_real(limit) and math.isfinite(limit) and limit > 0):
                raise ValueError(f"{name} must be None or a finite number > 0 ({unit}), got {limit!r}")
        if not (_is_real(control_hz) and math.isfinite(control_hz) and control_hz > 0):
            raise ValueError(f"control_hz must be a finite number > 0 (Hz), got {control_hz!r}")
        if not (_is_real(physics_hz) and math.isfinite(physics_hz) and physics_hz >= control_hz):
            raise ValueError(
                f"physics_hz must be a finite number >= control_hz ({control_hz}) (Hz), got {physics_hz!r}"
            )
        ratio = physics_hz / control_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"physics_hz ({physics_hz}) must be an integer multiple of control_hz ({control_hz})")
        # An int, not anything >= 1: 2.5 would silently run 2 rows.
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        # RK4 on the motor lag ω̇ = (ω_cmd − ω)/τ is unstable for a step h > 2.785·τ; τ >= h keeps a margin (a
        # lag faster than the physics step is not resolved by it anyway).
        tau = getattr(params, "motor_time_constant", 0.0)
        physics_dt = 1.0 / physics_hz
        if 0.0 < tau < physics_dt * (1.0 - 1e-12):
            raise ValueError(
                f"params.motor_time_constant must be 0 (no lag) or >= the physics step 1/physics_hz = {physics_dt:g} s "
                f"(RK4 is unstable for a faster lag), got {tau!r}; raise physics_hz or the time constant"
            )
        self.spec = spec
        self.task = task
        self.params = params
        self.num_envs = int(num_envs)
        self.control_dt = 1.0 / control_hz
        self.substeps = int(round(ratio))
        self.physics_dt = self.control_dt / self.substeps
        self.weights = reward_weights
        self.limits = spec.limits
        if reward_weights.tilt > 0.0 and not hasattr(self.vehicle, "tilt_angles"):
            raise ValueError(
                f"reward weight 'tilt' applies to vehicles with tilting rotors (TiltQuad); {spec.name} has none, "
                f"so it must be 0, got {reward_weights.tilt}"
            )

        bounds_fn = spec.command_bounds or self.vehicle.command_bounds
        low, high = (np.asarray(b, dtype=float) for b in bounds_fn(params))
        self.command_low, self.command_high = low, high
        self._command_scale = 0.5 * (high - low)
        self._command_mid = 0.5 * (high + low)
        # The actuator actions the physics steps on (the reward's effort and smoothness terms are on them) ...
        self.vehicle_trim_action = self.command_to_action(
            self.vehicle.inputs_to_command(self.vehicle.hover_inputs(params), params)
        )
        # ... and the policy's, which an action interface maps to them (see step).
        self.interface = None if action_interface == "vehicle" else spec.action_interfaces[action_interface](
            params, self.control_dt
        )  # fmt: skip
        self.action_size = low.shape[0] if self.interface is None else self.interface.size
        self.trim_action = self.vehicle_trim_action if self.interface is None else self.interface.trim_action
        self.observation_frame = observation_frame

        head, tail = _base_blocks(self.limits)
        extras = [(name, None, bound) for name, (_, bound) in spec.extras.items()]
        probe = self.vehicle.hover_state(params)[None]
        extras = [(name, spec.extras[name][0](probe, params).shape[-1], bound) for name, _, bound in extras]
        self.observation_layout: dict[str, slice] = {}
        bounds = []
        start = 0
        for name, size, bound in head + extras + tail:
            self.observation_layout[name] = slice(start, start + size)
            bounds.append(np.full(size, bound))
            start += size
        # The compiled pass writes the blocks above; the optional integral and saturated-error blocks follow them
        # (see step).
        self._obs_high64 = np.concatenate(bounds).astype(np.float32).astype(np.float64)
        self.integral_observation = bool(integral_observation)
        self.position_error_limit = None if position_error_limit is None else float(position_error_limit)
        self.attitude_error_limit = None if attitude_error_limit is None else float(attitude_error_limit)
        for name, bound in (
            ("position_error_integral", INTEGRAL_LIMIT if self.integral_observation else None),
            ("position_error_saturated", self.position_error_limit),
            ("attitude_error_saturated", self.attitude_error_limit),
        ):
            if bound is not None:
                self.observation_layout[name] = slice(start, start + 3)
                bounds.append(np.full(3, bound))
                start += 3
        self.obs_high = np.concatenate(bounds).astype(np.float32)
        self.obs_size = start

        n = self.num_envs
        self.state = np.repeat(probe, n, axis=0)
        self.steps = np.zeros(n, dtype=np.int64)  # control steps since reset; time = steps · control_dt
        self.prev_action = np.repeat(self.vehicle_trim_action[None], n, axis=0)
        self.setpoint_rotation = np.repeat(np.eye(3)[None], n, axis=0)
        self._diverged = np.zeros(n, dtype=bool)
        self._initial_state_scale = 1.0
        self.position_error_integral = np.zeros((n, 3))  # ∫ e_p dt since reset (m·s), clipped; see step
        # Constants of the compiled observation/reward pass (see _step_rows).
        lim, w = self.limits, self.weights
        self._constants = np.array(
            [w.position, w.attitude, w.velocity, w.rates, w.effort, w.smoothness, w.termination,
             lim.position_error, lim.tilt is not None, np.cos(lim.tilt) if lim.tilt is not None else 0.0,
             lim.speed, lim.body_rates, w.precision, w.precision_scale], dtype=np.float64,
        )  # fmt: skip
        self._no_extras = np.zeros((n, 0))
        self._ref_cache: np.ndarray | None = None
        self._level = spatial.euler_zyx_to_rot(np.zeros(3))  # the setpoint rotation of zero Euler offsets
        # What every reset draws around: the half-widths of the initial state (rows p, v, Euler angles, ω), of the
        # setpoint's Euler angles, and a Hover task's setpoint position (its trajectory is constant).
        ranges = self.task.ranges
        self._initial_half_widths = np.array(
            [np.asarray(w, dtype=float) for w in (ranges.position, ranges.velocity, ranges.euler, ranges.body_rates)]
        )
        self._setpoint_half_range = np.asarray(self.task.setpoint_euler_range, dtype=float)
        self._setpoint_position = self.task.trajectory(np.zeros(1)).position[0] if self.task.name == "Hover" else None
        # Disturbances: None keeps the nominal code path untouched (bit for bit).
        self.disturbances = disturbances if disturbances is not None and disturbances.active else None
        self.dist: DisturbanceProcess | None = None
        if self.disturbances is not None:
            trim_command = self.action_to_command(self.vehicle_trim_action)
            self.dist = DisturbanceProcess(self.disturbances, spec.name, params, n, self.control_dt, trim_command)
        # The parameter rows the physics integrates: the nominal vector for every row, or under randomisation one
        # row per episode, ``params_vector`` of its randomised Params (refreshed at each reset, see reset_rows), so
        # the whole batch still integrates in one compiled call.
        self._pvec = self.vehicle.params_vector(params)
        self._randomised = self.dist is not None and self.disturbances.has_randomisation
        self._param_rows = np.repeat(self._pvec[None], n if self._randomised else 1, axis=0)  # (N or 1, P)
        # The fused step (one compiled call per env step, see _control_steps): for a vehicle with such a kernel,
        # without disturbances that act during a step (randomisation acts at reset only: it is the parameter
        # rows), and with extra observation blocks that are entries of the state.
        self._extras_index = _state_entries(spec, params, probe.shape[-1])
        self.fused = (
            self.vehicle.__name__ in _CONTROL_STEPS and self._extras_index is not None
            and (self.disturbances is None or not self.disturbances.acts_during_steps)
        )  # fmt: skip
        if self.fused:
            # The kernels are looked up by name at each step, not kept here: a pickled env (SubprocVecEnv) would
            # carry the numba dispatchers otherwise.
            self._kernel_key = self.vehicle.__name__
            self._action_map = np.stack([self._command_mid, self._command_scale, self.vehicle_trim_action])
            self._work_width = max(probe.shape[-1], self.vehicle.INPUT_SIZE, low.shape[0], KINEMATICS_SIZE)
            self._obs_base_size = self._obs_high64.shape[0]

    @property
    def vehicle(self) -> ModuleType:
        """The vehicle module (its pure model functions)."""
        return self.spec.module

    @property
    def t(self) -> np.ndarray:
        """Simulated time of every row since its reset (s), shape ``(N,)``."""
        return self.steps * self.control_dt

    # ----------------------------------------------------------------------------------------------------------
    # Action map (public through the envs as action_to_command / command_to_action)
    def action_to_command(self, action: np.ndarray) -> np.ndarray:
        """Affine map of actions in [-1, 1] (clipped) to the physical command, batch-first."""
        a = np.asarray(action, dtype=float)
        size = self._command_mid.shape[0]
        a = np.broadcast_to(a, np.broadcast_shapes(a.shape, (size,)))
        _, command, _ = _clip_actions(np.ascontiguousarray(a.reshape(-1, size)), self._command_mid,
                                      self._command_scale)  # fmt: skip
        return command.reshape(a.shape)

    def command_to_action(self, command: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`action_to_command` (commands outside the bounds map outside [-1, 1])."""
        return (np.asarray(command, dtype=float) - self._command_mid) / self._command_scale

    # ----------------------------------------------------------------------------------------------------------
    def reference(self, t: np.ndarray, rows: np.ndarray | slice = slice(None)) -> Reference:
        """The reference at times ``t`` for the episodes in ``rows`` (setpoint attitude per episode)."""
        ref = self.task.trajectory(t)
        if self.task.name == "Hover":
            ref = Reference.setpoint(ref.position, self.setpoint_rotation[rows])
        return ref

    @property
    def initial_state_scale(self) -> float:
        """Factor in [0, 1] on the half-widths of the random initial state (1: the task's distribution).

        A training curriculum starts small, so an untrained policy first meets states it can learn to hold,
        and widens to 1 (see ``curriculum`` in :mod:`rwvtol_gym.training`). At 1 the draws are the task's own,
        bit for bit; evaluation always runs at 1.
        """
        return self._initial_state_scale

    @initial_state_scale.setter
    def initial_state_scale(self, value: float) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"initial_state_scale must be a real number in [0, 1], got {value!r}")
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"initial_state_scale must be in [0, 1], got {value}")
        self._initial_state_scale = float(value)

    def reset_rows(self, rows: np.ndarray, rngs: list[np.random.Generator], options: dict | None) -> None:
        """Draw new episodes for ``rows`` (indices), one generator per row.

        Options (validated): ``initial_state`` — ``"nominal"`` pins the task's nominal state (the report's
        initial condition for ``Track``), or an explicit state vector of the vehicle's layout.
        """
        pinned = self.check_reset_options(options)  # before any draw: a rejected reset leaves no trace
        v = self.vehicle
        nom = self.task.nominal
        half, widths = self._setpoint_half_range, self._initial_half_widths
        random_setpoint = bool(np.any(half > 0))
        base = np.eye(3) if self.task.setpoint_rotation is None else self.task.setpoint_rotation
        # ``rng.uniform(low, high)`` is ``low + (high − low)·u`` of the next doubles u of ``rng.random``: one
        # draw of every double a row needs, then that arithmetic, gives the same numbers at a fraction of the
        # cost of five calls (tests/test_envs.py rebuilds the draws with rng.uniform, bit for bit).
        scale = self._initial_state_scale
        low, high = -scale * widths, scale * widths
        draws = (3 if random_setpoint else 0) + (0 if pinned is not None else widths.size)
        # Every row's doubles from its own generator, then the states of all the rows in batch-first calls:
        # row by row, building the rotations and the state cost ~100 µs a row, a fifth of the time of a
        # random-action VectorEnv at N = 4096 (its episodes end after ~130 steps). The arithmetic is elementwise,
        # so each row gets the numbers of a one-row reset, bit for bit (tests/test_envs.py).
        if len(rngs) != len(rows):
            raise ValueError(f"reset_rows needs one generator per row: {len(rows)} rows, {len(rngs)} generators")
        u = np.empty((len(rows), draws))
        if draws:
            for k, rng in enumerate(rngs):
                u[k] = rng.random(draws)
        if random_setpoint:
            # uniform(-half, half): low = -half, high - low = half - (-half), in that order
            euler_rotation = spatial.euler_zyx_to_rot(-half + (half - -half) * u[:, :3])
            u = u[:, 3:]
        else:
            # A fixed setpoint's R(0, 0, 0) is the same matrix every episode: computed once (self._level).
            euler_rotation = self._level
        self.setpoint_rotation[rows] = base @ euler_rotation
        if pinned is not None and not isinstance(pinned, str):
            self.state[rows] = pinned
        else:
            shape = (-1, *widths.shape)
            offsets = low + (high - low) * u.reshape(shape) if pinned is None else np.zeros(widths.shape)  # "nominal"
            p = np.asarray(nom.position) + offsets[..., 0, :]
            if self._setpoint_position is not None:
                p = p + self._setpoint_position
            vel = np.asarray(nom.velocity) + offsets[..., 1, :]
            R = spatial.euler_zyx_to_rot(np.asarray(nom.euler) + offsets[..., 2, :])
            w = np.asarray(nom.body_rates) + offsets[..., 3, :]
            self.state[rows] = v.make_state(p, vel, R, w, self.params)
        self.steps[rows] = 0
        self.prev_action[rows] = self.vehicle_trim_action
        self.position_error_integral[rows] = 0.0
        if self._ref_cache is not None and self.task.name == "Hover":
            # New setpoint attitudes: of the cached rows (p_d, 0, 0, 0, R_d, 0) only the reset rows' R_d change.
            self._ref_cache[rows, 12:21] = self.setpoint_rotation[rows].reshape(-1, 9)
        if self.dist is not None:
            # Drawn after the initial state, so the initial states are those of the nominal env.
            rows = np.asarray(rows, dtype=np.int64)
            self.dist.reset_rows(rows, rngs)
            if self._randomised:
                # The uncached packing: every draw is new, and would only evict the nominal vectors from the cache.
                pack = getattr(self.vehicle.params_vector, "__wrapped__", self.vehicle.params_vector)
                for row in rows:
                    self._param_rows[row] = pack(self.dist.true_params[row])
            if self.dist.corrupts_observations:
                kin = self.dist.noisy_kinematics(self.vehicle.kinematics(self.state), rows)
                obs = _observe_rows(kin, self._extras(), self._reference_rows(), self._obs_high64)
                self.dist.push_observation(obs, rows, reset=True)

    def check_reset_options(self, options: dict | None) -> str | np.ndarray | None:
        """Validate reset ``options`` without changing anything; returns the ``initial_state`` to use.

        Returns:
            ``None`` (random initial states), ``"nominal"``, or the explicit state after the vehicle's attitude
            projection.

        Raises:
            ValueError: For an unknown option, or an ``initial_state`` that is neither ``"nominal"`` nor a real,
                finite state of the vehicle's length whose attitude is a rotation: a unit quaternion (the
                hexacopter) or an orthonormal R with det +1, to :data:`ATTITUDE_TOLERANCE`.
        """
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        options = dict(options or {})
        pinned = options.pop("initial_state", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; allowed: ['initial_state']")
        if pinned is None:
            return None
        if isinstance(pinned, str):
            if pinned != "nominal":
                raise ValueError(f"options['initial_state'] must be 'nominal' or a state vector, got {pinned!r}")
            return pinned
        return _check_state(pinned, self.vehicle, self.params, self.state.shape[1])

    # ----------------------------------------------------------------------------------------------------------
    def step(
        self, action: np.ndarray, frozen: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Advance every row by one control period.

        Args:
            action: Actions, shape ``(N, action_size)``; must be finite (clipped to [-1, 1]).
            frozen: Optional bool mask of rows whose step the caller discards (a VectorEnv's NEXT_STEP
                autoreset): their disturbance processes neither advance nor draw random numbers.

        Returns:
            ``(obs, reward, terminated, info)`` with batch-first arrays; ``info`` holds the reward terms,
            the tracking errors and ``termination_reason`` (an index into :data:`TERMINATION_REASONS`, −1
            when not terminated); with wind or gusts also ``wind`` (N, 3), the wind of this period (m/s).

        Raises:
            ValueError: If the action has the wrong shape or is not finite.
        """
        action = np.asarray(action, dtype=float)
        if action.shape != (self.num_envs, self.action_size):
            raise ValueError(f"action must have shape {(self.num_envs, self.action_size)}, got {action.shape}")
        if self.interface is not None:
            if not np.all(np.isfinite(action)):
                raise ValueError("action must be finite (got NaN or inf)")
            action = self.command_to_action(self.interface.command(self.state, action))
        if not action.flags.c_contiguous:
            action = np.ascontiguousarray(action)
        if self.fused:
            obs, out, reason = self.advance(action)
            info = dict(zip(_INFO_KEYS, out[1:], strict=True))
            info["termination_reason"] = reason
        else:
            obs, out, reason, info = self._step_general(action, frozen)
        obs = self._in_observation_frame(obs)
        saturated = self._saturated_position_error(obs)  # once a step: integrated and appended below
        if self.integral_observation:
            # Integrate the position error the policy observes (noisy and delayed where the sensors are;
            # saturated where position_error_limit is set), as a flight computer would, clipped against wind-up;
            # rows whose step the caller discards keep theirs.
            live_rows = slice(None) if frozen is None else ~np.asarray(frozen, dtype=bool)
            self.position_error_integral[live_rows] = np.clip(
                self.position_error_integral[live_rows] + saturated[live_rows] * self.control_dt,
                -INTEGRAL_LIMIT,
                INTEGRAL_LIMIT,
            )
        reward = out[0]
        if self.weights.tilt > 0.0:
            # Not in the compiled pass: it is one vehicle's term, and off (0) by default.
            alpha = self.vehicle.tilt_angles(self.state) / self.params.tilt_limit
            info["reward_tilt"] = -self.weights.tilt * np.mean(alpha * alpha, axis=1)
            reward = reward + info["reward_tilt"]
        return self._with_extra_blocks(obs, saturated), reward, reason >= 0, info

    def advance(
        self, action: np.ndarray, out: np.ndarray | None = None, reason: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nominal step of every row as raw arrays, in one compiled call (only where :attr:`fused`).

        The single env calls this directly: it validates the action's type and shape itself and reuses its
        own ``out`` and ``reason`` buffers, so the step allocates nothing but the observation.

        Args:
            action: Actuator actions ``(N, len(command_low))`` (an ``action_interface``'s are mapped to them
                by :meth:`step` first), a C-contiguous float32 or float64 array; must be finite (clipped to
                [-1, 1]).
            out: Optional ``(9, N)`` float64 buffer for ``out`` (a new array by default).
            reason: Optional ``(N,)`` int64 buffer for ``reason`` (a new array by default).

        Returns:
            ``(obs, out, reason)``: float32 observations ``(N, obs_size)`` without the integral block;
            ``out`` ``(9, N)``, the reward (without the ``tilt`` term, which :meth:`step` adds) and then the
            ``info`` terms in ``_INFO_KEYS`` order; the termination
            reason per row (an index into :data:`TERMINATION_REASONS`, −1 when not terminated).

        Raises:
            ValueError: If an action is not finite (then nothing has changed).
        """
        n = self.num_envs
        obs = np.empty((n, self._obs_base_size), dtype=np.float32)
        if out is None:
            out = np.empty((9, n))
        if reason is None:
            reason = np.empty(n, dtype=np.int64)
        kernel, args = self.control_step_call(action, obs, out, reason)
        if not kernel(*args):
            raise ValueError("action must be finite (got NaN or inf)")
        return obs, out, reason

    def control_step_call(
        self, action: np.ndarray, obs: np.ndarray, out: np.ndarray, reason: np.ndarray
    ) -> tuple[Any, tuple[Any, ...]]:
        """The compiled fused step of :meth:`advance` and its arguments, uncalled.

        :meth:`advance` calls ``kernel(*args)``; ``benchmarks/step_rate.py`` times the call alone, to tell the
        compiled step from the Python around it and from numba's dispatch of its arguments.
        """
        n = self.num_envs
        ref = self._ref_cache
        if ref is None:  # the reference at the new time, (steps + 1)·control_dt, as self.t after the step
            ref = self._reference_rows(t=(self.steps + 1) * self.control_dt)
        threads = integrators.PARALLEL_MIN_ROWS
        kernel = _CONTROL_STEPS[self._kernel_key][1 if threads is not None and n >= threads else 0]
        args = (self.state, action, self.prev_action, self.steps, self._action_map, self._pvec, self._param_rows,
                self.physics_dt, self.substeps, self._extras_index, ref, self._obs_high64, self._constants, obs, out,
                reason, self._diverged, self._work_width)  # fmt: skip
        return kernel, args

    def _step_general(
        self, action: np.ndarray, frozen: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """The step of :meth:`step` with disturbances (or extras that are not state entries), before the integral."""
        action, command, finite = _clip_actions(action, self._command_mid, self._command_scale)
        if not finite:
            raise ValueError("action must be finite (got NaN or inf)")
        dist = self.dist
        if dist is None:
            inputs = self.vehicle.command_to_inputs(command, self.params)
            # Compiled RK4 sub-steps with the attitude projection; a row whose step is not finite keeps its
            # last finite state (the projection cannot take NaN, and the final observation must stay finite)
            # and terminates with "non_finite_state".
            self.state, self._diverged = self.vehicle.integrate_rows(
                self.state, inputs, self.params, self.physics_dt, self.substeps
            )
        else:
            live = np.ones(self.num_envs, dtype=bool) if frozen is None else ~np.asarray(frozen, dtype=bool)
            # The nominal params map commands to inputs (the flight software's model); the physics runs on
            # each row's (possibly randomised) params.
            inputs = self.vehicle.command_to_inputs(dist.command(command, live), self.params)
            wind = dist.wind.copy()
            external = dist.external(self.vehicle.kinematics(self.state), live)
            self._integrate_disturbed(inputs, external)
            dist.advance(live)
        self.steps += 1
        obs, out, reason = _step_rows(
            self.vehicle.kinematics(self.state), self._extras(), self._reference_rows(), self.state,
            self._diverged, action, self.prev_action, self.vehicle_trim_action, self._obs_high64, self._constants,
        )  # fmt: skip
        self.prev_action = action
        info = dict(zip(_INFO_KEYS, out[1:], strict=True))
        info["termination_reason"] = reason
        if dist is not None:
            if dist.options.has_wind:
                info["wind"] = wind
            if dist.corrupts_observations:
                rows = np.flatnonzero(live)
                kin = dist.noisy_kinematics(self.vehicle.kinematics(self.state), rows)
                noisy = _observe_rows(kin, self._extras(), self._reference_rows(), self._obs_high64)
                dist.push_observation(noisy, rows, reset=False)
                obs = dist.obs_out.copy()
        return obs, out, reason, info

    def _saturated_position_error(self, obs: np.ndarray) -> np.ndarray:
        """The position-error block of ``obs`` (float32), saturated at ``position_error_limit`` where it is set."""
        error = obs[:, self.observation_layout["position_error"]]
        if self.position_error_limit is None:
            return error  # as observed, so that the integral's arithmetic is that of the runs before the option
        return _saturate(error, self.position_error_limit)

    def _with_extra_blocks(self, obs: np.ndarray, saturated: np.ndarray | None = None) -> np.ndarray:
        """``obs`` with the optional blocks appended: the integral, the saturated position error (``saturated``,
        where the caller has it already), then the saturated attitude error."""
        blocks = [obs]
        if self.integral_observation:
            blocks.append(self.position_error_integral.astype(np.float32))
        if self.position_error_limit is not None:
            blocks.append(self._saturated_position_error(obs) if saturated is None else saturated)
        if self.attitude_error_limit is not None:
            blocks.append(_saturate(obs[:, self.observation_layout["attitude_error"]], self.attitude_error_limit))
        return blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=1)

    def _integrate_disturbed(self, inputs: np.ndarray, external: np.ndarray | None) -> None:
        """The RK4 sub-steps with an external wrench and, under randomisation, each row's own params.

        One compiled call for the batch: row ``i`` integrates with ``_param_rows[i]`` (its episode's randomised
        ``Params``, packed), the same arithmetic as a one-row call, so a VectorEnv row equals the single env.
        """
        self.state, self._diverged = self.vehicle.integrate_rows(
            self.state, inputs, self._param_rows, self.physics_dt, self.substeps, external
        )

    def observe(self, ref: Reference | None = None) -> np.ndarray:
        """The observation of every row, float32, clipped into the declared bounds (never NaN).

        With sensor noise or delay (and no explicit ``ref``) it is what the policy was last given: the
        noisy, delayed observation recorded at the last reset or step of each row.
        """
        if ref is None and self.dist is not None and self.dist.corrupts_observations:
            return self._with_extra_blocks(self._in_observation_frame(self.dist.obs_out.copy()))
        return self._with_extra_blocks(
            self._in_observation_frame(
                _observe_rows(
                    self.vehicle.kinematics(self.state), self._extras(), self._reference_rows(ref), self._obs_high64
                )
            )
        )

    def _in_observation_frame(self, obs: np.ndarray) -> np.ndarray:
        """The base blocks of ``obs`` (float32, world frame) in :attr:`observation_frame` (see the class).

        Turned from the observed float32 blocks, as a flight computer would turn its measurements, and clipped
        into the declared bounds again (float32 rounding may put an entry of ``R_dᵀR`` a hair above 1).
        """
        if self.observation_frame == "world":
            return obs
        lay = self.observation_layout
        obs = np.array(obs, dtype=np.float32, copy=True)
        Rd = obs[:, lay["ref_rotation"]].reshape(-1, 3, 3).astype(float)
        R = obs[:, lay["rotation"]].reshape(-1, 3, 3).astype(float)
        for key in _WORLD_VECTORS:
            obs[:, lay[key]] = np.einsum("nji,nj->ni", Rd, obs[:, lay[key]].astype(float))
        obs[:, lay["rotation"]] = np.einsum("nji,njk->nik", Rd, R).reshape(-1, 9)
        obs[:, lay["ref_rotation"]] = _IDENTITY_ROW
        high = self.obs_high[: obs.shape[1]]
        return np.clip(obs, -high, high, out=obs)

    def _extras(self) -> np.ndarray:
        """The vehicle's extra observation blocks of every row, concatenated, ``(N, k)`` (``k`` may be 0)."""
        if not self.spec.extras:
            return self._no_extras
        blocks = [fn(self.state, self.params) for fn, _ in self.spec.extras.values()]
        return np.ascontiguousarray(blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=-1))

    def _reference_rows(self, ref: Reference | None = None, t: np.ndarray | None = None) -> np.ndarray:
        """The reference of every row packed as the observation's tail: ``(N, 33)`` = p, v, a, j, R, ω.

        ``ref`` given is packed as is; otherwise the reference at ``t`` (default :attr:`t`). A
        :class:`~rwvtol_gym.tasks.Setpoint` does not change with time, so its rows are kept until the next
        :meth:`reset_rows` (which draws new setpoint attitudes).
        """
        if ref is None:
            if self._ref_cache is not None:
                return self._ref_cache
            ref = self.reference(self.t if t is None else t)
            constant = isinstance(self.task.trajectory, Setpoint)
        else:
            constant = False
        n = self.num_envs
        packed = np.concatenate(
            [np.broadcast_to(a, (n,) + a.shape[-1:]) for a in
             (ref.position, ref.velocity, ref.acceleration, ref.jerk, ref.rotation.reshape(-1, 9), ref.body_rates)],
            axis=-1,
        )  # fmt: skip
        if constant:
            self._ref_cache = packed
        return packed

    def decode_observation(self, obs: np.ndarray) -> dict[str, Any]:
        """Physical quantities from observations ``(N, obs_size)`` (what a classical controller needs).

        Returns:
            ``position``, ``velocity`` (world), ``rotation`` (N, 3, 3), ``body_rates``, each extra block by
            name, the raw blocks under their layout names, and ``reference`` (a :class:`Reference`).

        Raises:
            ValueError: With ``observation_frame="setpoint"``, whose observation no longer holds R_d.
        """
        if self.observation_frame != "world":
            raise ValueError(
                f"decode_observation needs world-frame observations; this env observes in the "
                f"{self.observation_frame!r} frame (observation_frame), which drops the setpoint attitude"
            )
        obs = np.asarray(obs, dtype=float).reshape(-1, self.obs_size)
        b = {name: obs[:, s] for name, s in self.observation_layout.items()}
        ref = Reference(
            position=b["ref_position"],
            velocity=b["ref_velocity"],
            acceleration=b["ref_acceleration"],
            jerk=b["ref_jerk"],
            rotation=spatial.project_to_so3(b["ref_rotation"].reshape(-1, 3, 3)),
            body_rates=b["ref_body_rates"],
            body_accel=np.zeros_like(b["ref_body_rates"]),
        )
        out: dict[str, Any] = dict(b)
        out.update(
            position=b["position_error"] + ref.position,
            velocity=b["velocity_error"] + ref.velocity,
            # float32 rounding leaves R slightly off SO(3); controllers need a true rotation.
            rotation=spatial.project_to_so3(b["rotation"].reshape(-1, 3, 3)),
            reference=ref,
        )
        return out

    # ----------------------------------------------------------------------------------------------------------
    def errors(self, ref: Reference | None = None) -> dict[str, np.ndarray]:
        """Tracking errors of every row: position (m), attitude geodesic (rad), velocity (m/s), rates (rad/s)."""
        err = _errors_rows(self.vehicle.kinematics(self.state), self._reference_rows(ref))
        return dict(zip(_INFO_KEYS[4:], err, strict=True))


# ----------------------------------------------------------------------------------------------------------------
# The compiled observation, error, reward and termination pass (one loop over rows, no small-array numpy calls).
# Inputs per row: the vehicle's kinematics (p, ṗ, R row-major, ω; see the vehicle modules' ``kinematics``), the
# extra observation blocks, and the packed reference (p_d, ṗ_d, p̈_d, p⃛_d, R_d, ω_d).

#: ``info`` keys of the rows of ``_step_rows``' float output after the reward, in order.
_INFO_KEYS = (
    "reward_tracking", "reward_effort", "reward_smoothness", "reward_termination",
    "position_error", "attitude_error", "velocity_error", "rate_error",
)  # fmt: skip


def info_terms(values: list[float]) -> dict[str, float]:
    """The ``info`` terms of one row from its ``out`` column after the reward (``_INFO_KEYS`` order).

    A dict display, not ``dict(zip(_INFO_KEYS, values))``: the single env builds one per step, and this is half
    the cost (a test checks the keys against ``_INFO_KEYS``).
    """
    tracking, effort, smoothness, termination, e_p, e_att, e_v, e_w = values
    return {
        "reward_tracking": tracking, "reward_effort": effort, "reward_smoothness": smoothness,
        "reward_termination": termination, "position_error": e_p, "attitude_error": e_att, "velocity_error": e_v,
        "rate_error": e_w,
    }  # fmt: skip


(_W_POS, _W_ATT, _W_VEL, _W_RATES, _W_EFFORT, _W_SMOOTH, _W_TERM, _LIM_POS, _HAS_TILT, _COS_TILT, _LIM_SPEED,
 _LIM_RATES, _W_PRECISION, _PRECISION_SCALE) = range(14)  # fmt: skip


@row_kernel
def _clip_action(a: float) -> float:
    # As np.clip to [-1, 1]: NaN passes through (the callers reject it).
    if a < -1.0:
        return -1.0
    if a > 1.0:
        return 1.0
    return a


@row_loop
def _clip_actions(action: np.ndarray, mid: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Actions ``(N, k)`` clipped to [-1, 1], their commands ``mid + scale·a``, and whether all were finite."""
    n_rows, k = action.shape
    clipped = np.empty((n_rows, k))
    command = np.empty((n_rows, k))
    finite = True
    for i in range(n_rows):
        for j in range(k):
            a = action[i, j]
            if not math.isfinite(a):
                finite = False
            a = _clip_action(a)
            clipped[i, j] = a
            command[i, j] = mid[j] + scale[j] * a
    return clipped, command, finite


@row_kernel
def _relative_rotation(kin: np.ndarray, ref: np.ndarray) -> tuple[float, ...]:
    """``M = Rᵀ R_d`` row-major, from a kinematics row (R at 6:15) and a reference row (R_d at 12:21)."""
    return (
        kin[6] * ref[12] + kin[9] * ref[15] + kin[12] * ref[18],
        kin[6] * ref[13] + kin[9] * ref[16] + kin[12] * ref[19],
        kin[6] * ref[14] + kin[9] * ref[17] + kin[12] * ref[20],
        kin[7] * ref[12] + kin[10] * ref[15] + kin[13] * ref[18],
        kin[7] * ref[13] + kin[10] * ref[16] + kin[13] * ref[19],
        kin[7] * ref[14] + kin[10] * ref[17] + kin[13] * ref[20],
        kin[8] * ref[12] + kin[11] * ref[15] + kin[14] * ref[18],
        kin[8] * ref[13] + kin[11] * ref[16] + kin[14] * ref[19],
        kin[8] * ref[14] + kin[11] * ref[17] + kin[14] * ref[20],
    )


@row_kernel
def _attitude_error(kin: np.ndarray, ref: np.ndarray) -> tuple[float, float, float]:
    """``e_R = ½ vee(RᵀR_d − R_dᵀR) = vee(RᵀR_d)`` (as :func:`rwvtol_gym.spatial.attitude_error`)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _relative_rotation(kin, ref)
    return 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)


@row_kernel
def _norm3(a: float, b: float, c: float) -> float:
    return math.sqrt(a * a + b * b + c * c)


@row_kernel
def _tracking_errors(kin: np.ndarray, ref: np.ndarray) -> tuple[float, float, float, float]:
    """``‖p − p_d‖``, the geodesic angle between R and R_d, ``‖ṗ − ṗ_d‖`` and ``‖ω − ω_d‖``."""
    e_p = _norm3(kin[0] - ref[0], kin[1] - ref[1], kin[2] - ref[2])
    e_v = _norm3(kin[3] - ref[3], kin[4] - ref[4], kin[5] - ref[5])
    e_w = _norm3(kin[15] - ref[21], kin[16] - ref[22], kin[17] - ref[23])
    # As spatial.geodesic_angle: atan2(‖vee(M)‖, (tr M − 1)/2), precise for small angles too.
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _relative_rotation(kin, ref)
    sin_theta = _norm3(0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01))
    cos_theta = 0.5 * (m00 + m11 + m22 - 1.0)
    return e_p, math.atan2(sin_theta, cos_theta), e_v, e_w


@row_kernel
def _put(obs: np.ndarray, k: int, value: float, high: np.ndarray) -> None:
    # nan_to_num (NaN and ±inf to 0), then clip into the Box, then float32.
    if not math.isfinite(value):
        value = 0.0
    h = high[k]
    obs[k] = min(max(value, -h), h)


@row_kernel
def _observation_row(kin: np.ndarray, extra: np.ndarray, ref: np.ndarray, high: np.ndarray, obs: np.ndarray) -> None:
    """One observation row in the layout of ``_base_blocks``: errors, R, e_R, ω, extras, then the reference."""
    for j in range(6):  # position_error, velocity_error
        _put(obs, j, kin[j] - ref[j], high)
    for j in range(9):  # rotation
        _put(obs, 6 + j, kin[6 + j], high)
    e0, e1, e2 = _attitude_error(kin, ref)
    _put(obs, 15, e0, high)
    _put(obs, 16, e1, high)
    _put(obs, 17, e2, high)
    for j in range(3):  # body_rates
        _put(obs, 18 + j, kin[15 + j], high)
    k = 21
    for j in range(extra.shape[0]):
        _put(obs, k + j, extra[j], high)
    k += extra.shape[0]
    for j in range(ref.shape[0]):
        _put(obs, k + j, ref[j], high)


@row_loop
def _observe_rows(kin: np.ndarray, extras: np.ndarray, ref: np.ndarray, high: np.ndarray) -> np.ndarray:
    obs = np.empty((kin.shape[0], high.shape[0]), dtype=np.float32)
    for i in range(kin.shape[0]):
        _observation_row(kin[i], extras[i], ref[i], high, obs[i])
    return obs


@row_loop
def _errors_rows(kin: np.ndarray, ref: np.ndarray) -> np.ndarray:
    out = np.empty((4, kin.shape[0]))
    for i in range(kin.shape[0]):
        out[0, i], out[1, i], out[2, i], out[3, i] = _tracking_errors(kin[i], ref[i])
    return out


@row_kernel
def _step_row(kin, extra, ref, state, diverged, action, prev_action, trim, high, c, obs, out, i):
    """Observation, reward terms, errors and termination reason of ROW ``i`` after its step.

    ``kin``, ``extra``, ``ref``, ``state``, ``action`` (clipped) and ``prev_action`` are the row's; ``obs`` is its
    float32 observation row; ``out[:, i]`` receives the reward, then the terms named by ``_INFO_KEYS``.

    Returns:
        The index of the first failing check in ``TERMINATION_REASONS`` order, or −1.
    """
    _observation_row(kin, extra, ref, high, obs)
    e_p, e_att, e_v, e_w = _tracking_errors(kin, ref)
    finite = not diverged
    for j in range(state.shape[0]):
        if not math.isfinite(state[j]):
            finite = False
    # The checks of TERMINATION_REASONS, in order; NaN comparisons fail the "within" tests.
    if not finite:
        r = 0
    elif not e_p <= c[_LIM_POS]:
        r = 1
    elif c[_HAS_TILT] != 0.0 and kin[14] < c[_COS_TILT]:  # cos(tilt) = R[2, 2]
        r = 2
    elif not _norm3(kin[3], kin[4], kin[5]) <= c[_LIM_SPEED]:
        r = 3
    elif not _norm3(kin[15], kin[16], kin[17]) <= c[_LIM_RATES]:
        r = 4
    else:
        r = -1
    terminated = r >= 0
    if not finite:  # a non-finite row's errors are reported (and costed) as 0
        e_p = e_att = e_v = e_w = 0.0
    cost = c[_W_POS] * e_p + c[_W_ATT] * e_att + c[_W_VEL] * e_v + c[_W_RATES] * e_w
    n_act = action.shape[0]
    effort = 0.0
    smooth = 0.0
    for j in range(n_act):
        d = action[j] - trim[j]
        effort += d * d
        d = action[j] - prev_action[j]
        smooth += d * d
    if terminated:
        tracking = 0.0
    elif c[_W_PRECISION] == 0.0:  # the wide kernel alone (v0's reward, bit for bit)
        tracking = math.exp(-cost)
    else:
        beta = c[_W_PRECISION]
        tracking = (1.0 - beta) * math.exp(-cost) + beta * math.exp(-c[_PRECISION_SCALE] * cost)
    r_effort = -c[_W_EFFORT] * (effort / n_act)
    r_smooth = -c[_W_SMOOTH] * (smooth / n_act)
    r_term = -c[_W_TERM] if terminated else 0.0
    out[0, i] = tracking + r_effort + r_smooth + r_term
    out[1, i], out[2, i], out[3, i], out[4, i] = tracking, r_effort, r_smooth, r_term
    out[5, i], out[6, i], out[7, i], out[8, i] = e_p, e_att, e_v, e_w
    return r


@row_loop
def _step_rows(kin, extras, ref, state, diverged, action, prev_action, trim, high, c):
    """:func:`_step_row` of every row after a step (the disturbed path; the nominal one is :func:`_control_steps`).

    Returns:
        ``(obs, out, reason)``: float32 observations; ``out`` (9, N) = reward, then the rows named by
        ``_INFO_KEYS``; the index of the first failing check in ``TERMINATION_REASONS`` order, or −1.
    """
    n_rows = kin.shape[0]
    obs = np.empty((n_rows, high.shape[0]), dtype=np.float32)
    out = np.empty((9, n_rows))
    reason = np.empty(n_rows, dtype=np.int64)
    for i in range(n_rows):
        reason[i] = _step_row(kin[i], extras[i], ref[i], state[i], diverged[i], action[i], prev_action[i], trim, high,
                              c, obs[i], out, i)  # fmt: skip
    return obs, out, reason


# ----------------------------------------------------------------------------------------------------------------
# The fused step: one compiled call per env step for the whole batch. Per row: clip and map the action, the
# vehicle's control period (command -> inputs -> RK4 sub-steps -> kinematics, its ``_control_row``), the extra
# observation blocks gathered from the state, then :func:`_step_row`. The physics of row ``i`` runs on its own
# parameter row, ``prows[i]`` of an ``(N, P)`` array (per-episode randomisation) or the one row of a ``(1, P)``
# array (every row nominal); the command maps to inputs with the nominal vector ``pcmd`` either way, as on the
# general path. The vehicle's kernel is a function argument of the inlined loops below, so each vehicle has its
# own cached wrappers naming it as a global (see the note in rwvtol_gym/integrators.py). numba caches by source
# file (its contents): after editing a vehicle kernel, delete this file's cached index
# (rwvtol_gym/envs/__pycache__/core.*.nbi) too, or its wrappers keep the old kernel; tests/test_compiled.py and
# tests/test_fused_step.py catch a stale cache that changes the numbers.

#: Scratch rows per vehicle row of :func:`_control_step_row`: the control period's, then the clipped action,
#: the command, the kinematics and the extra observation blocks.
_STEP_WORK_ROWS = CONTROL_WORK_ROWS + 4


@njit(inline="always", error_model="numpy")
def _actions_finite(action):
    for i in range(action.shape[0]):
        for j in range(action.shape[1]):
            if not math.isfinite(action[i, j]):
                return False
    return True


@njit(inline="always", error_model="numpy")
def _control_step_row(control_row, i, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                      extras_index, ref, high, c, obs, out, reason, diverged, work):  # fmt: skip
    """One env step of row ``i`` in place (state, previous action, step count, divergence flag)."""
    n_act = action.shape[1]
    a = work[CONTROL_WORK_ROWS, :n_act]
    command = work[CONTROL_WORK_ROWS + 1]
    kin = work[CONTROL_WORK_ROWS + 2]
    extra = work[CONTROL_WORK_ROWS + 3, : extras_index.shape[0]]
    for j in range(n_act):
        v = _clip_action(action[i, j])
        a[j] = v
        command[j] = amap[0, j] + amap[1, j] * v  # mid + scale·a, as _clip_actions
    x = state[i]
    d = control_row(x, command, pcmd, prows[i] if prows.shape[0] > 1 else prows[0], dt, n_steps, work, kin)
    diverged[i] = d
    for j in range(extras_index.shape[0]):
        extra[j] = x[extras_index[j]]
    reason[i] = _step_row(kin, extra, ref[i], x, d, a, prev_action[i], amap[2], high, c, obs[i], out, i)
    for j in range(n_act):
        prev_action[i, j] = a[j]
    steps[i] += 1


@njit(inline="always", error_model="numpy")
def _control_steps(control_row, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps, extras_index,
                   ref, high, c, obs, out, reason, diverged, width):  # fmt: skip
    """Every row's env step, serially; ``False`` (and nothing changed) if an action is not finite.

    Args:
        state: ``(N, n)``, advanced in place; ``prev_action`` ``(N, k)``, ``steps`` ``(N,)`` and ``diverged``
            ``(N,)`` updated in place.
        action: ``(N, k)`` actions (float32 or float64), clipped to [-1, 1] here.
        amap: ``(3, k)``: the command's mid-points, half-widths and the trim action.
        pcmd: The nominal parameter vector, which maps the command to the model inputs.
        prows: The parameter rows the physics integrates: ``(N, P)``, one per row, or ``(1, P)`` for all.
        dt, n_steps: The RK4 sub-steps.
        extras_index: State entries that form the extra observation blocks.
        ref: ``(N, 33)`` packed reference at the new time; ``high``, ``c``: as :func:`_step_row`.
        obs, out, reason: Outputs ``(N, obs)`` float32, ``(9, N)``, ``(N,)`` (see :func:`_step_rows`).
        width: Scratch width, at least the state, input, action and kinematics sizes.
    """
    if not _actions_finite(action):
        return False
    work = np.empty((_STEP_WORK_ROWS, width))
    for i in range(state.shape[0]):
        _control_step_row(control_row, i, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                          extras_index, ref, high, c, obs, out, reason, diverged, work)  # fmt: skip
    return True


@row_loop
def _control_steps_helicopter(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps, extras_index, ref,
                              high, c, obs, out, reason, diverged, width):  # fmt: skip
    return _control_steps(_helicopter_control_row, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                          extras_index, ref, high, c, obs, out, reason, diverged, width)  # fmt: skip


@row_loop
def _control_steps_hexacopter(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps, extras_index, ref,
                              high, c, obs, out, reason, diverged, width):  # fmt: skip
    return _control_steps(_hexacopter_control_row, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                          extras_index, ref, high, c, obs, out, reason, diverged, width)  # fmt: skip


@row_loop
def _control_steps_tiltquad(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps, extras_index, ref,
                            high, c, obs, out, reason, diverged, width):  # fmt: skip
    return _control_steps(_tiltquad_control_row, state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                          extras_index, ref, high, c, obs, out, reason, diverged, width)  # fmt: skip


# The prange twins (from integrators.PARALLEL_MIN_ROWS rows): the same row kernel, so each row equals the serial
# loop's bit for bit. A prange loop cannot be inlined from a generic function, hence the loop in each wrapper.
@njit(cache=True, parallel=True, error_model="numpy")
def _control_steps_parallel_helicopter(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                                       extras_index, ref, high, c, obs, out, reason, diverged, width):  # fmt: skip
    if not _actions_finite(action):
        return False
    work = np.empty((state.shape[0], _STEP_WORK_ROWS, width))
    for i in prange(state.shape[0]):
        _control_step_row(_helicopter_control_row, i, state, action, prev_action, steps, amap, pcmd, prows, dt,
                          n_steps, extras_index, ref, high, c, obs, out, reason, diverged, work[i])  # fmt: skip
    return True


@njit(cache=True, parallel=True, error_model="numpy")
def _control_steps_parallel_hexacopter(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                                       extras_index, ref, high, c, obs, out, reason, diverged, width):  # fmt: skip
    if not _actions_finite(action):
        return False
    work = np.empty((state.shape[0], _STEP_WORK_ROWS, width))
    for i in prange(state.shape[0]):
        _control_step_row(_hexacopter_control_row, i, state, action, prev_action, steps, amap, pcmd, prows, dt,
                          n_steps, extras_index, ref, high, c, obs, out, reason, diverged, work[i])  # fmt: skip
    return True


@njit(cache=True, parallel=True, error_model="numpy")
def _control_steps_parallel_tiltquad(state, action, prev_action, steps, amap, pcmd, prows, dt, n_steps,
                                     extras_index, ref, high, c, obs, out, reason, diverged, width):  # fmt: skip
    if not _actions_finite(action):
        return False
    work = np.empty((state.shape[0], _STEP_WORK_ROWS, width))
    for i in prange(state.shape[0]):
        _control_step_row(_tiltquad_control_row, i, state, action, prev_action, steps, amap, pcmd, prows, dt,
                          n_steps, extras_index, ref, high, c, obs, out, reason, diverged, work[i])  # fmt: skip
    return True


#: The fused step of each vehicle module: (serial, parallel).
_CONTROL_STEPS = {
    helicopter.__name__: (_control_steps_helicopter, _control_steps_parallel_helicopter),
    hexacopter.__name__: (_control_steps_hexacopter, _control_steps_parallel_hexacopter),
    tiltquad.__name__: (_control_steps_tiltquad, _control_steps_parallel_tiltquad),
}

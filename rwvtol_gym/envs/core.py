"""The batched simulation core shared by the single env and the VectorEnv.

:class:`RotorcraftSim` steps N vehicles of one kind on one task in lock-step: action map, RK4 sub-steps,
observation, reward and termination, all as batch-first array operations over the vehicle module's pure
functions. The Gymnasium classes in :mod:`rwvtol_gym.envs.rotorcraft_env` and
:mod:`rwvtol_gym.envs.vector` are thin shells around it, so a single env is exactly a batch of one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from rwvtol_gym import spatial
from rwvtol_gym.integrators import rk4_step
from rwvtol_gym.tasks import Reference, Trajectory

# Termination reasons, in the order they are checked; ``info["termination_reason"]`` holds the name.
TERMINATION_REASONS = ("non_finite_state", "out_of_bounds", "tilt_limit", "divergent_speed", "divergent_rates")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward (see the env docstrings for the formula).

    The tracking term is ``exp(−cost)`` with
    ``cost = position·‖e_p‖ + attitude·θ + velocity·‖e_v‖ + rates·‖ω − ω_d‖`` (θ the geodesic attitude
    error), bounded in (0, 1] so that staying alive is always worth more than crashing. The cost is linear in
    the error norms, not quadratic: a quadratic cost is flat near the target (exp(−0.1²) = 0.99), which left
    agents hovering a decimetre off. The effort and smoothness terms are small penalties on the action; a
    termination costs ``termination``.
    """

    position: float = 1.0  # 1/m
    attitude: float = 0.5  # 1/rad
    velocity: float = 0.1  # s/m
    rates: float = 0.05  # s/rad
    effort: float = 0.02  # per mean squared action deviation from trim
    smoothness: float = 0.02  # per mean squared action change
    termination: float = 50.0  # one-off penalty on a termination

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"reward weight {name!r} must be finite and >= 0, got {value}")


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
    """

    name: str
    module: ModuleType
    default_params: str
    command_names: tuple[str, ...]
    extras: dict[str, tuple[Any, float]] = field(default_factory=dict)
    limits: Limits = field(default_factory=Limits)
    rotor_positions: Any = None
    command_bounds: Any = None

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


# Observation blocks common to all vehicles: name -> (size, half-width bound of the Box).
def _base_blocks(limits: Limits) -> list[tuple[str, int, float]]:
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
    ) -> None:
        if not (np.isfinite(control_hz) and control_hz > 0):
            raise ValueError(f"control_hz must be > 0, got {control_hz}")
        if not (np.isfinite(physics_hz) and physics_hz >= control_hz):
            raise ValueError(f"physics_hz must be >= control_hz ({control_hz}), got {physics_hz}")
        ratio = physics_hz / control_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"physics_hz ({physics_hz}) must be an integer multiple of control_hz ({control_hz})")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.spec = spec
        self.task = task
        self.params = params
        self.num_envs = int(num_envs)
        self.control_dt = 1.0 / control_hz
        self.substeps = int(round(ratio))
        self.physics_dt = self.control_dt / self.substeps
        self.weights = reward_weights
        self.limits = spec.limits

        bounds_fn = spec.command_bounds or self.vehicle.command_bounds
        low, high = (np.asarray(b, dtype=float) for b in bounds_fn(params))
        self.command_low, self.command_high = low, high
        self._command_scale = 0.5 * (high - low)
        self._command_mid = 0.5 * (high + low)
        self.action_size = low.shape[0]
        self.trim_action = self.command_to_action(
            self.vehicle.inputs_to_command(self.vehicle.hover_inputs(params), params)
        )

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
        self.obs_high = np.concatenate(bounds).astype(np.float32)
        self.obs_size = start

        n = self.num_envs
        self.state = np.repeat(probe, n, axis=0)
        self.steps = np.zeros(n, dtype=np.int64)  # control steps since reset; time = steps · control_dt
        self.prev_action = np.repeat(self.trim_action[None], n, axis=0)
        self.setpoint_rotation = np.repeat(np.eye(3)[None], n, axis=0)
        self._diverged = np.zeros(n, dtype=bool)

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
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        return self._command_mid + self._command_scale * a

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

    def reset_rows(self, rows: np.ndarray, rngs: list[np.random.Generator], options: dict | None) -> None:
        """Draw new episodes for ``rows`` (indices), one generator per row.

        Options (validated): ``initial_state`` — ``"nominal"`` pins the task's nominal state (the report's
        initial condition for ``Track``), or an explicit state vector of the vehicle's layout.
        """
        options = dict(options or {})
        pinned = options.pop("initial_state", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; allowed: ['initial_state']")
        v = self.vehicle
        nom, rng_ = self.task.nominal, self.task.ranges
        for row, rng in zip(rows, rngs, strict=True):
            half = np.asarray(self.task.setpoint_euler_range)
            euler_d = rng.uniform(-half, half) if np.any(half > 0) else np.zeros(3)
            base = np.eye(3) if self.task.setpoint_rotation is None else self.task.setpoint_rotation
            self.setpoint_rotation[row] = base @ spatial.euler_zyx_to_rot(euler_d)
            if isinstance(pinned, str):
                if pinned != "nominal":
                    raise ValueError(f"options['initial_state'] must be 'nominal' or a state vector, got {pinned!r}")
                offsets = [np.zeros(3)] * 4
            elif pinned is not None:
                state = np.asarray(pinned, dtype=float)
                if state.shape != self.state.shape[1:] or not np.all(np.isfinite(state)):
                    raise ValueError(
                        f"options['initial_state'] must be a finite state of shape {self.state.shape[1:]}, "
                        f"got shape {state.shape}"
                    )
                self.state[row] = v.project(state)
                continue
            else:
                offsets = [rng.uniform(-np.asarray(w), np.asarray(w)) for w in
                           (rng_.position, rng_.velocity, rng_.euler, rng_.body_rates)]  # fmt: skip
            ref0 = self.task.trajectory(np.zeros(1))
            p = np.asarray(nom.position) + offsets[0]
            if self.task.name == "Hover":
                p = p + ref0.position[0]
            vel = np.asarray(nom.velocity) + offsets[1]
            R = spatial.euler_zyx_to_rot(np.asarray(nom.euler) + offsets[2])
            w = np.asarray(nom.body_rates) + offsets[3]
            self.state[row] = v.make_state(p, vel, R, w, self.params)
        self.steps[rows] = 0
        self.prev_action[rows] = self.trim_action

    # ----------------------------------------------------------------------------------------------------------
    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Advance every row by one control period.

        Args:
            action: Actions, shape ``(N, action_size)``; must be finite (clipped to [-1, 1]).

        Returns:
            ``(obs, reward, terminated, info)`` with batch-first arrays; ``info`` holds the reward terms,
            the tracking errors and ``termination_reason`` (an index into :data:`TERMINATION_REASONS`, −1
            when not terminated).

        Raises:
            ValueError: If the action has the wrong shape or is not finite.
        """
        action = np.asarray(action, dtype=float)
        if action.shape != (self.num_envs, self.action_size):
            raise ValueError(f"action must have shape {(self.num_envs, self.action_size)}, got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError("action must be finite (got NaN or inf)")
        action = np.clip(action, -1.0, 1.0)
        inputs = self.vehicle.command_to_inputs(self.action_to_command(action), self.params)
        x = self.state
        f, project = self.vehicle.derivative, self.vehicle.project
        diverged = np.zeros(self.num_envs, dtype=bool)
        with np.errstate(all="ignore"):  # a divergent row is caught as non-finite, not as a warning
            for _ in range(self.substeps):
                x_next = rk4_step(f, x, inputs, self.params, self.physics_dt)
                bad = ~np.all(np.isfinite(x_next), axis=-1)
                if np.any(bad):
                    # Keep the row's last finite state: the SVD projection cannot take NaN, and the episode's
                    # final observation must stay finite. The row terminates with "non_finite_state".
                    x_next[bad] = x[bad]
                    diverged |= bad
                x = project(x_next)
        self.state = x
        self._diverged = diverged
        self.steps += 1
        ref = self.reference(self.t)
        reward, terminated, info = self._reward_and_termination(action, ref)
        self.prev_action = action
        return self.observe(ref), reward, terminated, info

    def observe(self, ref: Reference | None = None) -> np.ndarray:
        """The observation of every row, float32, clipped into the declared bounds (never NaN)."""
        if ref is None:
            ref = self.reference(self.t)
        v, x = self.vehicle, self.state
        R = v.rotation(x)
        blocks = {
            "position_error": v.position(x) - ref.position,
            "velocity_error": v.velocity(x) - ref.velocity,
            "rotation": R.reshape(-1, 9),
            "attitude_error": spatial.attitude_error(R, ref.rotation),
            "body_rates": v.body_rates(x),
            "ref_position": ref.position,
            "ref_velocity": ref.velocity,
            "ref_acceleration": ref.acceleration,
            "ref_jerk": ref.jerk,
            "ref_rotation": ref.rotation.reshape(-1, 9),
            "ref_body_rates": ref.body_rates,
        }
        for name, (fn, _) in self.spec.extras.items():
            blocks[name] = fn(x, self.params)
        obs = np.concatenate([blocks[name] for name in self.observation_layout], axis=-1)
        obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        return np.clip(obs, -self.obs_high, self.obs_high).astype(np.float32)

    def decode_observation(self, obs: np.ndarray) -> dict[str, Any]:
        """Physical quantities from observations ``(N, obs_size)`` (what a classical controller needs).

        Returns:
            ``position``, ``velocity`` (world), ``rotation`` (N, 3, 3), ``body_rates``, each extra block by
            name, the raw blocks under their layout names, and ``reference`` (a :class:`Reference`).
        """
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
    def errors(self, ref: Reference) -> dict[str, np.ndarray]:
        """Tracking errors of every row: position (m), attitude geodesic (rad), velocity (m/s), rates (rad/s)."""
        v, x = self.vehicle, self.state
        R = v.rotation(x)
        return {
            "position_error": np.linalg.norm(v.position(x) - ref.position, axis=-1),
            "attitude_error": spatial.geodesic_angle(R, ref.rotation),
            "velocity_error": np.linalg.norm(v.velocity(x) - ref.velocity, axis=-1),
            "rate_error": np.linalg.norm(v.body_rates(x) - ref.body_rates, axis=-1),
        }

    def _reward_and_termination(
        self, action: np.ndarray, ref: Reference
    ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        w, lim = self.weights, self.limits
        with np.errstate(all="ignore"):  # overflowing rows terminate below; no warnings for them
            err = self.errors(ref)
            finite = ~self._diverged & np.all(np.isfinite(self.state), axis=-1)
            tilt_cos = self.vehicle.rotation(self.state)[:, 2, 2]
            checks = [
                ~finite,
                ~(err["position_error"] <= lim.position_error),
                (tilt_cos < np.cos(lim.tilt)) if lim.tilt is not None else np.zeros(self.num_envs, bool),
                ~(np.linalg.norm(self.vehicle.velocity(self.state), axis=-1) <= lim.speed),
                ~(np.linalg.norm(self.vehicle.body_rates(self.state), axis=-1) <= lim.body_rates),
            ]
        reason = np.full(self.num_envs, -1)
        for k in range(len(checks) - 1, -1, -1):  # the first failing check in TERMINATION_REASONS order wins
            reason[checks[k]] = k
        terminated = reason >= 0
        e = {k: np.where(finite, v, 0.0) for k, v in err.items()}
        cost = (
            w.position * e["position_error"]
            + w.attitude * e["attitude_error"]
            + w.velocity * e["velocity_error"]
            + w.rates * e["rate_error"]
        )
        terms = {
            "reward_tracking": np.where(terminated, 0.0, np.exp(-cost)),
            "reward_effort": -w.effort * np.mean((action - self.trim_action) ** 2, axis=-1),
            "reward_smoothness": -w.smoothness * np.mean((action - self.prev_action) ** 2, axis=-1),
            "reward_termination": np.where(terminated, -w.termination, 0.0),
        }
        reward = terms["reward_tracking"] + terms["reward_effort"] + terms["reward_smoothness"]
        reward = reward + terms["reward_termination"]
        info = dict(terms)
        info.update(e)
        info["termination_reason"] = reason
        return reward, terminated, info

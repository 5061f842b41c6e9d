"""The Gymnasium env shell shared by the three vehicles: one :class:`RotorcraftSim` row behind ``gym.Env``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rwvtol_gym.disturbances import Disturbances, resolve
from rwvtol_gym.envs.core import (
    TERMINATION_REASONS,
    RewardWeights,
    RotorcraftSim,
    Task,
    VehicleSpec,
    check_actions,
    info_terms,
)
from rwvtol_gym.envs.render import Renderer

#: Action dtypes the single env's step hands to the compiled step as they are (anything else is converted).
_FLOAT_DTYPES = frozenset((np.dtype(np.float32), np.dtype(np.float64)))


def resolve_params(spec: VehicleSpec, params: Any) -> Any:
    """A ``Params`` object from a preset name, a ``Params`` object or ``None`` (the spec's default preset)."""
    if params is None:
        params = spec.default_params
    if isinstance(params, str):
        try:
            return spec.module.get_params(params)
        except ValueError as exc:
            raise ValueError(f"params: {exc}") from exc
    if not isinstance(params, spec.module.Params):
        raise ValueError(
            f"params must be a preset name {sorted(spec.module.PRESETS)} or a {spec.module.__name__}.Params, "
            f"got {type(params).__name__}"
        )
    return params


def check_observation_width(obs: Any, size: int) -> np.ndarray:
    """``obs`` as an array after checking it is ``(size,)`` or ``(N, size)``.

    A flat reshape would re-cut, say, a batch of 45 Hexacopter observations (width 51) into 51 observations of
    width 45 without an error.
    """
    arr = np.asarray(obs)
    if arr.ndim not in (1, 2) or arr.shape[-1] != size:
        raise ValueError(f"observation must have shape ({size},) or (N, {size}), got {arr.shape}")
    return arr


def resolve_weights(reward_weights: RewardWeights | dict | None) -> RewardWeights:
    """Reward weights from a :class:`RewardWeights`, a dict of overrides, or ``None`` (defaults)."""
    if reward_weights is None:
        return RewardWeights()
    if isinstance(reward_weights, RewardWeights):
        return reward_weights
    if not isinstance(reward_weights, dict):
        raise ValueError(
            f"reward_weights must be a RewardWeights, a dict of its fields or None, got {type(reward_weights).__name__}"
        )
    allowed = set(RewardWeights.__dataclass_fields__)
    unknown = set(reward_weights) - allowed
    if unknown:
        raise ValueError(f"unknown reward_weights key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    return RewardWeights(**reward_weights)


def resolve_disturbances(disturbances: Disturbances | dict | str | None) -> Disturbances:
    """Disturbance options from a :class:`Disturbances`, a dict of its fields, a condition name or ``None``."""
    return resolve(disturbances)


class SimShell:
    """What the single env and the VectorEnv forward to their :class:`RotorcraftSim` alike (a mixin)."""

    sim: RotorcraftSim

    @property
    def initial_state_scale(self) -> float:
        """Factor on the random initial state's half-widths (a curriculum knob); see :class:`RotorcraftSim`."""
        return self.sim.initial_state_scale

    @initial_state_scale.setter
    def initial_state_scale(self, value: float) -> None:
        self.sim.initial_state_scale = value


class RotorcraftEnv(SimShell, gym.Env):
    """Base class of the vehicle envs; the subclasses' docstrings document each vehicle and task.

    Subclasses set the class attributes ``spec_factory`` (a function returning the :class:`VehicleSpec`) and
    ``task_factories`` (task name → function(params) returning the :class:`Task`).
    """

    # One frame per control step: render() draws the current state and Gymnasium's RecordVideo (and SB3's
    # VecVideoRecorder) call it after every step, so render_fps is the control rate (100 Hz by default) and a
    # video plays in real time. For another control_hz the instance gets its own copy (see __init__).
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}
    vehicle_spec: VehicleSpec
    task_factories: dict[str, Any]

    def __init__(
        self,
        task: str = "Hover",
        params: Any = None,
        control_hz: float = 100.0,
        physics_hz: float = 1000.0,
        reward_weights: RewardWeights | dict | None = None,
        render_mode: str | None = None,
        disturbances: Disturbances | dict | str | None = None,
        integral_observation: bool = False,
        position_error_limit: float | None = None,
        attitude_error_limit: float | None = None,
        action_interface: str = "vehicle",
        observation_frame: str = "world",
    ) -> None:
        if not isinstance(task, str) or task not in self.task_factories:
            raise ValueError(f"task must be one of {sorted(self.task_factories)}, got {task!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        spec = self.vehicle_spec
        self.params = resolve_params(spec, params)
        self.task: Task = self.task_factories[task](self.params)
        self.disturbances = resolve_disturbances(disturbances)
        self.sim = RotorcraftSim(
            spec,
            self.task,
            self.params,
            1,
            control_hz,
            physics_hz,
            resolve_weights(reward_weights),
            self.disturbances,
            integral_observation,
            position_error_limit,
            attitude_error_limit,
            action_interface,
            observation_frame,
        )
        self.render_mode = render_mode
        self.control_dt = self.sim.control_dt
        fps = 1.0 / self.control_dt
        fps = round(fps) if abs(fps - round(fps)) < 1e-9 else fps
        if fps != self.metadata["render_fps"]:
            # render_fps depends on a constructor argument here, so this instance shadows the class attribute
            # with a copy (the class's dict, shared by every env, is never mutated); Gymnasium's MuJoCo envs
            # likewise tie render_fps to their dt.
            self.metadata = {**type(self).metadata, "render_fps": fps}
        self.observation_layout = self.sim.observation_layout
        high = self.sim.obs_high
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.sim.action_size,), dtype=np.float32)
        self._renderer: Renderer | None = None
        # Buffers of the compiled step's reward terms and termination reason: read into Python values at once.
        self._out = np.empty((9, 1))
        self._reason = np.empty(1, dtype=np.int64)
        # Whether a step can take the one-call path (fixed at construction), and the action shape it checks.
        sim = self.sim
        self._one_call = (
            sim.fused
            and not sim.integral_observation
            and sim.position_error_limit is None
            and sim.attitude_error_limit is None
            and sim.weights.tilt == 0
            and sim.interface is None
            and sim.observation_frame == "world"
        )
        self._action_shape = self.action_space.shape

    # --- public maps a controller uses ----------------------------------------------------------------------
    def action_to_command(self, action: np.ndarray) -> np.ndarray:
        """Physical command (see the Action Space table) of actions in [-1, 1]; batch-first, clipped."""
        return self.sim.action_to_command(action)

    def command_to_action(self, command: np.ndarray) -> np.ndarray:
        """Action of a physical command; the inverse of :meth:`action_to_command` inside the bounds."""
        return self.sim.command_to_action(command)

    def action_to_inputs(self, action: np.ndarray) -> np.ndarray:
        """Model inputs of the vehicle's ``derivative`` (e.g. signed squared spin speeds) for actions."""
        return self.sim.vehicle.command_to_inputs(self.action_to_command(action), self.params)

    def inputs_to_action(self, inputs: np.ndarray) -> np.ndarray:
        """Action for model inputs; the inverse of :meth:`action_to_inputs` inside the bounds."""
        return self.command_to_action(self.sim.vehicle.inputs_to_command(inputs, self.params))

    def decode_observation(self, obs: np.ndarray) -> dict[str, Any]:
        """Physical quantities of observations, batch-first (see :meth:`RotorcraftSim.decode_observation`).

        Raises:
            ValueError: If ``obs`` is not ``(obs_dim,)`` or ``(N, obs_dim)`` of this env's width.
        """
        return self.sim.decode_observation(check_observation_width(obs, self.sim.obs_size))

    @property
    def state(self) -> np.ndarray:
        """The vehicle's full physical state (copy), layout as in its vehicle module."""
        return self.sim.state[0].copy()

    @property
    def time(self) -> float:
        """Simulated time since reset (s)."""
        return float(self.sim.t[0])

    # --- Gymnasium API ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        self.sim.check_reset_options(options)  # before reseeding: a rejected reset leaves no trace
        super().reset(seed=seed)
        self.sim.reset_rows(np.array([0]), [self.np_random], options)
        if self._renderer is not None:
            self._renderer.clear()
        obs = self.sim.observe()[0]
        if self.render_mode == "human":
            self.render()
        return obs, self._get_reset_info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        sim = self.sim
        if (
            self._one_call and type(action) is np.ndarray and action.dtype in _FLOAT_DTYPES
            and action.shape == self._action_shape and action.flags.c_contiguous
        ):  # fmt: skip
            # The common case in one compiled call (which rejects a non-finite action before changing
            # anything), and the info dict straight from its output: this is most of a step's cost otherwise.
            obs, out, reason = sim.advance(action[None], self._out, self._reason)
            values = out.ravel().tolist()  # (9, 1): the reward, then the info terms, as Python floats
            info = info_terms(values[1:])
            r = reason.item()
            info["termination_reason"] = TERMINATION_REASONS[r] if r >= 0 else None
            info["time"] = sim.steps.item() * sim.control_dt  # = self.time, without the array product
            if self.render_mode == "human":
                self.render()
            return obs[0], values[0], r >= 0, False, info
        a = check_actions(action, self.action_space.shape)
        obs, reward, terminated, info = sim.step(a[None])
        reason = int(info["termination_reason"][0])
        out = {k: float(v[0]) if v.ndim == 1 else v[0].copy() for k, v in info.items() if k != "termination_reason"}
        out["termination_reason"] = TERMINATION_REASONS[reason] if reason >= 0 else None
        out["time"] = self.time
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), bool(terminated[0]), False, out

    def _get_reset_info(self) -> dict:
        info = {"time": 0.0, "state": self.state}
        dist = self.sim.dist
        if dist is not None:
            if dist.options.has_wind:
                info["wind"] = dist.wind[0].copy()
            if dist.options.has_randomisation:
                info["true_params"] = dist.true_params[0]
        return info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.vehicle_spec, self.params, self.render_mode)
        ref = self.sim.reference(self.sim.t, slice(0, 1))
        return self._renderer.draw(
            self.sim.state[0], ref.position[0], self.time, ref_rotation=ref.rotation[0], action=self.sim.prev_action[0]
        )

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

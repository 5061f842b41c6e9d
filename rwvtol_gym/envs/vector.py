"""Natively batched VectorEnv: N vehicles in one :class:`RotorcraftSim`, the same core as the single env.

Registered as each id's ``vector_entry_point``::

    envs = gym.make_vec("rwvtol/Hexacopter-Hover-v1", num_envs=64, vectorization_mode="vector_entry_point")

Row ``i`` seeded with ``seed + i`` reproduces a single env reset with ``seed + i`` (as ``SyncVectorEnv`` seeds).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rwvtol_gym.envs.core import TERMINATION_REASONS, RotorcraftSim, check_actions
from rwvtol_gym.envs.rotorcraft_env import (
    RotorcraftEnv,
    SimShell,
    check_observation_width,
    resolve_disturbances,
    resolve_params,
    resolve_weights,
)

#: ``info["termination_reason"]`` by reason index, "" (not terminated) last so that index −1 finds it.
_REASON_NAMES = np.array((*TERMINATION_REASONS, ""), dtype=object)


class RotorcraftVectorEnv(SimShell, VectorEnv):
    """``num_envs`` copies of a :class:`RotorcraftEnv` subclass, stepped in one batched call.

    Args:
        env_class: The single-env class (gives the vehicle spec and tasks).
        num_envs: Number of sub-environments.
        max_episode_steps: Truncation length (from the registration); ``None`` never truncates.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after an episode ends
            returns the reset observation with zero reward) or ``AutoresetMode.SAME_STEP`` (reset at once;
            the final observation is in ``info["final_obs"]``, as SB3 expects).
        **kwargs: The single env's arguments (``task``, ``params``, ``control_hz``, ``physics_hz``,
            ``reward_weights``, ``disturbances``, ``integral_observation``, ``position_error_limit``,
            ``attitude_error_limit``, ``action_interface``, ``observation_frame``).
    """

    def __init__(
        self,
        env_class: type[RotorcraftEnv],
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        task: str = "Hover",
        params: Any = None,
        control_hz: float = 100.0,
        physics_hz: float = 1000.0,
        reward_weights: Any = None,
        render_mode: str | None = None,
        disturbances: Any = None,
        integral_observation: bool = False,
        position_error_limit: float | None = None,
        attitude_error_limit: float | None = None,
        action_interface: str = "vehicle",
        observation_frame: str = "world",
    ) -> None:
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {autoreset_mode!r}")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int | np.integer)
            or max_episode_steps < 1
        ):  # fmt: skip
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
        if not isinstance(task, str) or task not in env_class.task_factories:
            raise ValueError(f"task must be one of {sorted(env_class.task_factories)}, got {task!r}")
        if render_mode is not None:
            raise ValueError("the VectorEnv does not render; use a single env with render_mode")
        spec = env_class.vehicle_spec
        self.params = resolve_params(spec, params)
        self.task = env_class.task_factories[task](self.params)
        self.disturbances = resolve_disturbances(disturbances)
        self.sim = RotorcraftSim(
            spec,
            self.task,
            self.params,
            num_envs,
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
        self.num_envs = int(num_envs)
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.render_mode = None
        self.control_dt = self.sim.control_dt
        self.observation_layout = self.sim.observation_layout
        high = self.sim.obs_high
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self.sim.action_size,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.max_episode_steps = max_episode_steps
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    # the same public maps as the single env, batch-first
    def action_to_command(self, action: np.ndarray) -> np.ndarray:
        """Physical command of actions; see :meth:`RotorcraftEnv.action_to_command`."""
        return self.sim.action_to_command(action)

    def command_to_action(self, command: np.ndarray) -> np.ndarray:
        """Action of physical commands; see :meth:`RotorcraftEnv.command_to_action`."""
        return self.sim.command_to_action(command)

    def decode_observation(self, obs: np.ndarray) -> dict[str, Any]:
        """Physical quantities of observations; see :meth:`RotorcraftEnv.decode_observation`."""
        return self.sim.decode_observation(check_observation_width(obs, self.sim.obs_size))

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        """Reset every sub-environment (``options`` may carry a boolean ``reset_mask`` of rows to reset).

        Everything is validated before anything changes: a rejected call keeps the state and generators.
        """
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            rows = np.arange(self.num_envs)
        else:
            m = np.asarray(mask)
            if m.dtype != np.bool_ or m.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must be {self.num_envs} booleans, got {mask!r}")
            rows = np.flatnonzero(m)
        self.sim.check_reset_options(options)
        rngs = {int(i): self._rngs[i] for i in rows}
        if seed is not None:
            if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
                seeds = [int(seed) + i for i in range(self.num_envs)]
            elif isinstance(seed, list | tuple):
                seeds = list(seed)
            else:
                raise ValueError(f"seed must be an int, a list of {self.num_envs} seeds or None, got {seed!r}")
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
            for i in rows:
                if seeds[i] is not None and (
                    isinstance(seeds[i], bool) or not isinstance(seeds[i], int | np.integer) or seeds[i] < 0
                ):  # fmt: skip
                    raise ValueError(f"seed {i} must be a non-negative integer or None, got {seeds[i]!r}")
            rngs = {int(i): seeding.np_random(None if seeds[i] is None else int(seeds[i]))[0] for i in rows}
        self.sim.reset_rows(rows, list(rngs.values()), options)
        for i, rng in rngs.items():
            self._rngs[i] = rng
        self._autoreset[rows] = False
        return self.sim.observe(), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        # Validated before the autoreset below draws the waiting rows' new episodes: a rejected call must not
        # consume their random numbers.
        actions = check_actions(actions, (self.num_envs, self.sim.action_size))
        sim = self.sim
        resetting = np.flatnonzero(self._autoreset)
        if resetting.size:  # NEXT_STEP: these rows ended last step; they reset now instead of stepping
            sim.reset_rows(resetting, [self._rngs[i] for i in resetting], None)
            saved = (sim.state[resetting].copy(), sim.prev_action[resetting].copy())
        frozen = None
        if resetting.size:
            frozen = np.zeros(self.num_envs, dtype=bool)
            frozen[resetting] = True
        obs, reward, terminated, info = sim.step(actions, frozen)
        if self.max_episode_steps is None:
            truncated = np.zeros(self.num_envs, dtype=bool)
        else:
            truncated = sim.steps >= self.max_episode_steps  # as TimeLimit: regardless of termination
        infos = self._infos(info, terminated | truncated)
        if resetting.size:
            sim.state[resetting], sim.prev_action[resetting] = saved
            sim.steps[resetting] = 0
            obs[resetting] = sim.observe()[resetting]
            reward[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
            for key in list(infos):
                if key.startswith("_"):
                    infos[key][resetting] = False
        done = terminated | truncated
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            ended = np.flatnonzero(done)
            if ended.size:
                final_obs = np.zeros_like(obs)
                final_obs[ended] = obs[ended]
                infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
                sim.reset_rows(ended, [self._rngs[i] for i in ended], None)
                obs[ended] = sim.observe()[ended]
        else:
            self._autoreset = done
        return obs, reward, terminated, truncated, infos

    def _infos(self, info: dict[str, np.ndarray], done: np.ndarray) -> dict[str, Any]:
        out: dict[str, Any] = {}
        everyone = np.ones(self.num_envs, dtype=bool)
        for key, value in info.items():
            if key == "termination_reason":
                continue
            out[key], out["_" + key] = value, everyone.copy()
        reason = info["termination_reason"]
        names = _REASON_NAMES[reason]  # reason −1 picks the last entry, ""
        out["termination_reason"], out["_termination_reason"] = names, reason >= 0
        out["time"], out["_time"] = self.sim.t.copy(), everyone.copy()
        return out

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the batch lives in this process."""

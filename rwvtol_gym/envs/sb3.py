"""Stable-Baselines3 ``VecEnv`` over the native :class:`RotorcraftVectorEnv` (no per-env Python objects).

SB3 wants same-step autoreset with the final observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]``; this adapter runs the VectorEnv in ``SAME_STEP`` mode and converts.
SB3 is imported here only, so the environments do not need it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from rwvtol_gym.envs.vector import RotorcraftVectorEnv


def make_sb3_vec_env(env_id: str, n_envs: int, seed: int | None = None, **kwargs: Any) -> RotorcraftSB3VecEnv:
    """An SB3 VecEnv of ``n_envs`` vehicles for a registered ``rwvtol/*`` id.

    Args:
        env_id: A registered id, e.g. ``"rwvtol/Hexacopter-Hover-v1"``.
        n_envs: Number of vehicles in the batch.
        seed: Seed of row 0 (row ``i`` gets ``seed + i``).
        **kwargs: Overrides of the registered env kwargs.
    """
    spec = gym.spec(env_id)
    if spec.vector_entry_point is None:
        raise ValueError(f"{env_id} has no native vector env")
    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        **kwargs,
    )
    return RotorcraftSB3VecEnv(venv, seed=seed)


class RotorcraftSB3VecEnv(VecEnv):
    """SB3 view of a :class:`RotorcraftVectorEnv` in ``SAME_STEP`` autoreset mode.

    Args:
        venv: The native vector env (its ``metadata["autoreset_mode"]`` must be ``SAME_STEP``).
        seed: Seed for the first reset.
    """

    def __init__(self, venv: RotorcraftVectorEnv, seed: int | None = None) -> None:
        if venv.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
            raise ValueError("the vector env must use AutoresetMode.SAME_STEP for SB3")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        if seed is not None:
            self.seed(seed)

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds[0] is not None else None
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        done = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            # Gymnasium's rule: a termination wins over the time limit on the same step, so SB3 does not
            # bootstrap the value of a crash that happened on the last step.
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if info["_termination_reason"][i]:
                infos[i]["termination_reason"] = info["termination_reason"][i]
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        method = getattr(self.venv, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

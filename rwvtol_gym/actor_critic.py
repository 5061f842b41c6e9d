"""An actor-critic policy whose critic sees more than its actor (an asymmetric, privileged critic).

The critic is used only in training, so it may see what the deployed actor should not. The use here: the
actor of a saturated outer loop (``position_error_limit``) acts on the saturated position error alone, while
the critic keeps the true distance, which its value of a vehicle far off depends on. With the saturated error
replacing the raw one for both, TiltQuad-Hover's PPO began to learn millions of steps later on two seeds of
three; with this policy every seed of the Hexacopter-Hover recipe met the 2 cm / 0.02 rad targets, which
TiltQuad-Hover's did not (see ``agents/hyperparams/ppo.yml``). The end-to-end quadrotor policies of Eschmann
et al. (2024) train their critic on privileged state in the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy


class PrivilegedCriticPolicy(ActorCriticPolicy):
    """SB3's ``ActorCriticPolicy`` with the observation columns ``actor_hidden`` zeroed for the actor only.

    The actor and the critic get their own features extractors (``share_features_extractor`` is always
    false); the actor's input has the hidden columns set to 0, so its weights on them get no gradient and its
    actions do not depend on them. The critic sees every column.

    Args:
        observation_space: A flat ``Box``.
        action_space: The action space.
        lr_schedule: The learning-rate schedule.
        actor_hidden: Indices of the observation columns the actor does not see (each in ``[0, obs_dim)``).
        **kwargs: ``ActorCriticPolicy``'s other arguments (``net_arch``, ``use_sde``, ...).

    Raises:
        ValueError: For a non-flat observation space, an index out of range or repeated, or
            ``share_features_extractor=True``.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any,
        actor_hidden: Sequence[int] = (),
        **kwargs: Any,
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"PrivilegedCriticPolicy needs a flat Box observation space, got {observation_space}")
        width = observation_space.shape[0]
        hidden = [int(i) for i in actor_hidden]
        if any(not 0 <= i < width for i in hidden) or len(set(hidden)) != len(hidden):
            raise ValueError(f"actor_hidden must be distinct column indices in [0, {width}), got {list(actor_hidden)}")
        if kwargs.pop("share_features_extractor", False):
            raise ValueError("PrivilegedCriticPolicy needs share_features_extractor=False (its critic sees more)")
        self.actor_hidden = hidden
        super().__init__(observation_space, action_space, lr_schedule, share_features_extractor=False, **kwargs)
        mask = th.ones(width)
        mask[hidden] = 0.0
        self.register_buffer("actor_mask", mask)

    def _actor_features(self, obs: th.Tensor) -> th.Tensor:
        return BasePolicy.extract_features(self, obs * self.actor_mask, self.pi_features_extractor)

    def extract_features(self, obs: th.Tensor, features_extractor: Any = None) -> tuple[th.Tensor, th.Tensor]:  # type: ignore[override]
        """The actor's features (hidden columns zeroed) and the critic's (every column)."""
        return self._actor_features(obs), BasePolicy.extract_features(self, obs, self.vf_features_extractor)

    def get_distribution(self, obs: th.Tensor) -> Distribution:
        """The action distribution, from the actor's view of ``obs``."""
        return self._get_action_dist_from_latent(self.mlp_extractor.forward_actor(self._actor_features(obs)))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return super()._get_constructor_parameters() | {"actor_hidden": self.actor_hidden}

"""An actor-critic policy whose critic sees more than its actor (an asymmetric, privileged critic).

The critic is used only in training, so it may see what the deployed actor should not. The use here: the
actor of a saturated outer loop (``position_error_limit``) acts on the saturated position error alone, while
the critic keeps the true distance, which its value of a vehicle far off depends on. With the saturated error
replacing the raw one for both, TiltQuad-Hover's PPO began to learn millions of steps later on two seeds of
three; with this policy every seed of the Hexacopter-Hover recipe met the 2 cm / 0.02 rad targets, which
TiltQuad-Hover's did not (see ``agents/hyperparams/ppo.yml``). The end-to-end quadrotor policies of Eschmann
et al. (2024) train their critic on privileged state in the same way.

:class:`PrivilegedCriticPolicy` is PPO's (an ``ActorCriticPolicy``); :class:`PrivilegedCriticTD3Policy` is the
same split for TD3, whose actor and target actor see the observation with the hidden columns zeroed while both
critics see it whole.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.td3.policies import Actor, TD3Policy


def _hidden_columns(owner: str, space: spaces.Space, actor_hidden: Sequence[int], kwargs: dict[str, Any]) -> list[int]:
    """``actor_hidden`` checked against ``space`` (a flat Box), with ``share_features_extractor`` popped from
    ``kwargs``: an actor that sees less cannot share the critic's features extractor."""
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"{owner} needs a flat Box observation space, got {space}")
    width = space.shape[0]
    hidden = [int(i) for i in actor_hidden]
    if any(not 0 <= i < width for i in hidden) or len(set(hidden)) != len(hidden):
        raise ValueError(f"actor_hidden must be distinct column indices in [0, {width}), got {list(actor_hidden)}")
    if kwargs.pop("share_features_extractor", False):
        raise ValueError(f"{owner} needs share_features_extractor=False (its critic sees more)")
    return hidden


def _actor_mask(space: spaces.Box, hidden: Sequence[int]) -> th.Tensor:
    """1 for each observation column the actor sees, 0 for the hidden ones."""
    mask = th.ones(space.shape[0])
    mask[list(hidden)] = 0.0
    return mask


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
        self.actor_hidden = _hidden_columns(type(self).__name__, observation_space, actor_hidden, kwargs)
        super().__init__(observation_space, action_space, lr_schedule, share_features_extractor=False, **kwargs)
        self.register_buffer("actor_mask", _actor_mask(observation_space, self.actor_hidden))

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


class _MaskedActor(Actor):
    """TD3's actor acting on the observation with the columns of ``actor_mask`` that are 0 zeroed."""

    def __init__(self, *args: Any, actor_mask: th.Tensor, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.register_buffer("actor_mask", actor_mask)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """The deterministic action, from the actor's view of ``obs``."""
        return self.mu(self.extract_features(obs * self.actor_mask, self.features_extractor))


class PrivilegedCriticTD3Policy(TD3Policy):
    """SB3's ``TD3Policy`` whose actor (and target actor) do not see the observation columns ``actor_hidden``.

    The critics see every column. As in :class:`PrivilegedCriticPolicy` the hidden columns are zeroed at the
    actor's input, so the actions do not depend on them; the CAPS terms of
    :class:`~rwvtol_gym.smooth_td3.SmoothTD3` act through the same actor.

    Args:
        observation_space: A flat ``Box``.
        action_space: The action space.
        lr_schedule: The learning-rate schedule.
        actor_hidden: Indices of the observation columns the actor does not see (each in ``[0, obs_dim)``).
        **kwargs: ``TD3Policy``'s other arguments (``net_arch``, ``n_critics``, ...).

    Raises:
        ValueError: For a non-flat observation space, an index out of range or repeated, or
            ``share_features_extractor=True``.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Any,
        actor_hidden: Sequence[int] = (),
        **kwargs: Any,
    ) -> None:
        # Set before TD3Policy.__init__, which builds the actors (make_actor).
        self.actor_hidden = _hidden_columns(type(self).__name__, observation_space, actor_hidden, kwargs)
        super().__init__(observation_space, action_space, lr_schedule, share_features_extractor=False, **kwargs)

    def make_actor(self, features_extractor: Any = None) -> Actor:
        """TD3's actor, masked."""
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        mask = _actor_mask(self.observation_space, self.actor_hidden)  # type: ignore[arg-type]
        return _MaskedActor(**actor_kwargs, actor_mask=mask).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return super()._get_constructor_parameters() | {"actor_hidden": self.actor_hidden}

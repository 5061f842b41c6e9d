"""TD3 with smooth actions: CAPS's temporal and spatial regularisers in the actor loss.

SB3's TD3 actors on these envs fly nearly bang-bang: on the benchmark's Hexacopter-Hover episodes the mean squared
change of their action per control step is 0.15 (0.17 on Helicopter-Hover before this), against PPO's 5e-4 to 8e-4.
The critic's gradient pushes a deterministic actor towards the action bounds, and nothing in its loss says that
neighbouring states should get neighbouring actions. CAPS (Mysore et al., "Regularizing Action Policies for
Smooth Control with Reinforcement Learning", ICRA 2021) says it in the loss:

    J(π) = −Q(s, π(s)) + λ_T·‖π(s) − π(s')‖ + λ_S·‖π(s) − π(s + ε)‖,   ε ~ N(0, σ²),

with s' the next observation of the replayed transition (``n_steps`` ahead with n-step returns) and s the
normalised observation (VecNormalize's units, so one σ fits every block). On Helicopter-Hover at 300k steps
(λ_T = λ_S = 1, σ = 0.05; see ``agents/hyperparams/td3.yml``) the actions change 200 times less per step, and the
five training seeds hover 1.2-2.7 cm off (median final error) where plain TD3 with the same settings was 4-10 cm off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import TD3
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional


@dataclass(frozen=True)
class ActionSmoothness:
    """The weights of the CAPS terms (YAML: ``action_smoothness: {temporal: 1.0, spatial: 1.0, sigma: 0.05}``).

    Attributes:
        temporal: λ_T, the weight of ‖π(s) − π(s')‖ (≥ 0).
        spatial: λ_S, the weight of ‖π(s) − π(s + ε)‖ (≥ 0).
        sigma: σ of the perturbation ε, in normalised observation units (> 0).
    """

    temporal: float = 1.0
    spatial: float = 1.0
    sigma: float = 0.05

    def __post_init__(self) -> None:
        for name, low_ok in (("temporal", True), ("spatial", True), ("sigma", False)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"action_smoothness.{name} must be a finite number, got {value!r}")
            if value < 0.0 or (value == 0.0 and not low_ok):
                bound = ">= 0" if low_ok else "> 0"
                raise ValueError(f"action_smoothness.{name} must be {bound}, got {value}")

    @classmethod
    def from_hyperparams(cls, raw: ActionSmoothness | dict[str, Any]) -> ActionSmoothness:
        """The weights of a recipe's ``action_smoothness`` mapping (or the object itself).

        Raises:
            ValueError: For anything but a mapping of the three keys, or a value out of range.
        """
        if isinstance(raw, cls):
            return raw
        if not isinstance(raw, dict) or not set(raw) <= {"temporal", "spatial", "sigma"}:
            raise ValueError(f"action_smoothness must be a mapping of temporal, spatial and sigma, got {raw!r}")
        return cls(**raw)


class SmoothTD3(TD3):
    """SB3's TD3 whose actor loss carries the CAPS terms of :class:`ActionSmoothness`.

    A saved model loads with plain ``TD3.load`` for acting (the policy is TD3's); resuming its training needs
    this class. Everything else (the critic update, target smoothing, delayed actor updates) is SB3's.

    Args:
        *args: TD3's positional arguments (policy, env, ...).
        action_smoothness: The CAPS weights, or a mapping of them.
        **kwargs: TD3's keyword arguments.
    """

    def __init__(self, *args: Any, action_smoothness: ActionSmoothness | dict[str, Any] | None = None, **kwargs: Any):
        # None only while SB3's load() builds the object before restoring the saved attributes.
        self.action_smoothness = (
            None if action_smoothness is None else ActionSmoothness.from_hyperparams(action_smoothness)
        )
        super().__init__(*args, **kwargs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's ``TD3.train`` (stable-baselines3 2.x) with the CAPS terms added to the actor's loss."""
        caps = self.action_smoothness
        if caps is None:
            super().train(gradient_steps, batch_size)
            return
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses, temporal, spatial = [], [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = data.discounts if data.discounts is not None else self.gamma
            with th.no_grad():
                noise = data.actions.clone().data.normal_(0, self.target_policy_noise)
                noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)
                next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
                target_q = data.rewards + (1 - data.dones) * discounts * next_q
            critic_loss = sum(functional.mse_loss(q, target_q) for q in self.critic(data.observations, data.actions))
            assert isinstance(critic_loss, th.Tensor)
            critic_losses.append(critic_loss.item())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            if self._n_updates % self.policy_delay == 0:
                actions = self.actor(data.observations)
                actor_loss = -self.critic.q1_forward(data.observations, actions).mean()
                loss = actor_loss
                # Terms of weight 0 are skipped, so that they cost nothing and draw no random numbers.
                if caps.temporal > 0.0:
                    term = th.linalg.vector_norm(actions - self.actor(data.next_observations), dim=1).mean()
                    loss = loss + caps.temporal * term
                    temporal.append(term.item())
                if caps.spatial > 0.0:
                    nearby = data.observations + caps.sigma * th.randn_like(data.observations)
                    term = th.linalg.vector_norm(actions - self.actor(nearby), dim=1).mean()
                    loss = loss + caps.spatial * term
                    spatial.append(term.item())
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                loss.backward()
                self.actor.optimizer.step()
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
                polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
                polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
        if temporal:
            self.logger.record("train/caps_temporal", np.mean(temporal))
        if spatial:
            self.logger.record("train/caps_spatial", np.mean(spatial))
        self.logger.record("train/critic_loss", np.mean(critic_losses))

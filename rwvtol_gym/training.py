"""Training of Stable-Baselines3 agents on the rwvtol envs, and loading them back as policies.

``train.py`` at the repository root is a thin command line over :func:`train`. A run directory holds::

    model.zip               the final SB3 model
    vecnormalize.pkl        its observation/return normalisation statistics (when ``normalize`` is on)
    config.yml              the resolved hyperparameters and run settings (algo, env_id, env_kwargs, ...)
    command.txt             the command line of every (re)start, one per line
    progress.csv            SB3's training log across resumes (the learning curve), plus learning_curve.png
    evaluations.npz         SB3's periodic evaluation record across resumes
    evaluation.json         the harness's metrics on fixed seeds after training (strict JSON: NaN is null)
    README.md               the model card, generated from the files above (rwvtol_gym.hub)
    checkpoints/steps_<N>/  model.zip (+ vecnormalize.pkl) after N environment steps, for --resume
    events.out.tfevents*    tensorboard logs (``tensorboard --logdir DIR``)

How the files are written, so that a kill at any moment leaves a run that resumes correctly:

- Every file but the appended logs (``progress.csv``, ``command.txt``, tensorboard's) goes to a hidden
  temporary name in its directory (``.<name>.tmp-<hex>...``) and is renamed into place; a checkpoint is a
  hidden directory renamed into place once its model and statistics are both in it, so a checkpoint exists
  whole or not at all. The next run in the directory removes the hidden leftovers. Files get the permissions
  of the umask.
- A checkpoint is written every ``checkpoint_freq`` steps, at the end of training and on SIGINT (Ctrl-C: the
  run saves a checkpoint, then raises ``KeyboardInterrupt``; a second Ctrl-C stops at once).
- At the end, in this order: the final checkpoint, ``vecnormalize.pkl``, ``model.zip`` (last of the pair, so a
  ``model.zip`` with the run's steps always has its statistics), ``learning_curve.png``, ``evaluation.json``.
  A training that is about to learn removes a stale ``evaluation.json`` first, so (with ``eval_episodes > 0``)
  ``evaluation.json`` marks a finished run.

Resuming (``resume=True``, ``--resume``) continues from :func:`latest_checkpoint`: the newest complete
checkpoint, or the final ``model.zip`` where no checkpoint is as new (runs shorter than the checkpoint
interval, runs from before this layout). ``progress.csv`` and ``evaluations.npz`` keep their rows up to the
resumed step and continue after it. The resumed run must have the same algo, env id, env kwargs,
normalisation, frame stack and training episode length (checked against ``config.yml``). A run without
``resume`` refuses a directory that holds checkpoints of an earlier run.
Runs from before this layout are read too: their flat ``checkpoints/model_<N>_steps.zip`` +
``vecnormalize_<N>_steps.pkl`` pairs (when complete) and their ``progress.<k>.csv`` parts (joined in the
learning curve).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import math
import os
import re
import shlex
import shutil
import signal
import sys
import threading
import time
import uuid
import warnings
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import rwvtol_gym  # noqa: F401  (registers the ids)
from rwvtol_gym.history import HistoryState, stack_observations

# SB3's PPO, SAC and TD3, and SB3-contrib's TQC (SAC with a distributional critic that drops the top quantiles:
# less over-estimation) and CrossQ (SAC with batch-normalised critics and no target network: high
# sample efficiency at one gradient step per env step), and SB3-contrib's RecurrentPPO (PPO with an LSTM
# policy, ``MlpLstmPolicy`` by default: memory that can infer the airframe it flies; the harness carries its
# state per episode).
ALGOS = ("ppo", "sac", "td3", "tqc", "crossq", "recurrentppo")
ON_POLICY = ("ppo", "recurrentppo")

# Hyperparameter names accepted per algorithm (passed to the SB3 constructor), mapped explicitly: no eval.
_COMMON = {"learning_rate", "gamma", "policy_kwargs", "verbose", "seed", "device"}
ALGO_KWARGS = {
    "ppo": _COMMON
    | {"n_steps", "batch_size", "n_epochs", "gae_lambda", "clip_range", "ent_coef", "vf_coef", "max_grad_norm"}
    # gSDE: exploration noise that is a function of the state, held for sde_sample_freq steps (see ppo.yml).
    | {"use_sde", "sde_sample_freq"},
    # n_steps on the off-policy algorithms: n-step returns in the critic's target (SB3's NStepReplayBuffer)
    "sac": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "tau", "train_freq", "gradient_steps", "ent_coef", "n_steps"}
    | {"target_entropy", "use_sde", "sde_sample_freq"},
    "td3": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "tau", "train_freq", "gradient_steps", "policy_delay"}
    | {"n_steps", "target_policy_noise", "target_noise_clip"}
    # CAPS's smooth-action terms in the actor loss (rwvtol_gym.smooth_td3.SmoothTD3)
    | {"action_smoothness"},
    "tqc": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "tau", "train_freq", "gradient_steps", "ent_coef"}
    | {"target_entropy", "top_quantiles_to_drop_per_net", "use_sde", "sde_sample_freq", "n_steps"},
    # no tau: CrossQ has no target network
    "crossq": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "train_freq", "gradient_steps", "ent_coef"}
    | {"target_entropy", "policy_delay", "n_steps"},
}
# RecurrentPPO takes PPO's arguments (its LSTM sizes go in policy_kwargs: lstm_hidden_size, n_lstm_layers, ...)
ALGO_KWARGS["recurrentppo"] = set(ALGO_KWARGS["ppo"])
# Run settings that are not SB3 constructor arguments.
RUN_KEYS = {
    "n_timesteps",
    "n_envs",
    "normalize",
    "action_noise",
    "eval_freq",
    "checkpoint_freq",
    "policy",
    "env_kwargs",
    "curriculum",
    "select_best",
    # K > 1: the agent acts on its last K observations, VecFrameStack(VecNormalize(venv), K) in training (see
    # :func:`train`) and a per-episode stack kept by :class:`AgentPolicy` outside it
    "frame_stack",
    # N: the training env truncates its episodes after N control steps (the periodic evaluation and the harness
    # keep the task's own length); more, shorter episodes put more of the initial transients in the data
    "train_episode_steps",
}
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}


@dataclass
class TrainConfig:
    """Everything a training run needs.

    Attributes:
        algo: One of :data:`ALGOS`.
        env_id: A registered ``rwvtol/*`` id.
        hyperparams: Resolved hyperparameters (see :func:`load_hyperparams`).
        timesteps: Total environment steps (overrides ``n_timesteps``).
        seed: Random seed.
        n_envs: Number of vehicles in the batched training env (overrides ``n_envs``).
        out: Run directory.
        resume: Continue the run in ``out`` from :func:`latest_checkpoint` (``FileNotFoundError`` where there is
            none: a directory with no complete checkpoint and no final model).
        eval_episodes: Episodes of the final harness evaluation (fixed seeds 0..N−1 offset by 10 000).
        progress_bar: Show SB3's progress bar.
        env_kwargs: Extra env keyword arguments (e.g. ``{"params": "report"}``).
        threads: Torch threads (1 by default: the small networks gain little from more, and two runs can then
            share a 2-core machine).
    """

    algo: str
    env_id: str
    hyperparams: dict[str, Any]
    timesteps: int
    seed: int = 0
    n_envs: int = 16
    out: Path = Path("runs/run")
    resume: bool = False
    eval_episodes: int = 20
    progress_bar: bool = True
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    threads: int = 1


def _check_in(name: str, value: Any, left: str, low: float, high: float, right: str) -> None:
    """Raise ``ValueError`` naming ``curriculum.<name>`` unless ``value`` is a number in the interval."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"curriculum.{name} must be a number, got {value!r}")
    above = value > low if left == "(" else value >= low
    below = value < high if right == ")" else value <= high
    if not (above and below):
        raise ValueError(f"curriculum.{name} must be in {left}{low:g}, {high:g}{right}, got {value}")


@dataclass(frozen=True)
class Curriculum:
    """Initial-state curriculum: the random initial state's half-widths grow from ``start`` to the task's own.

    The scale (:attr:`rwvtol_gym.envs.core.RotorcraftSim.initial_state_scale`) is ``start`` at step 0 and
    rises linearly to 1 at ``until`` × the run's timesteps, then stays at 1. An untrained policy first meets
    small offsets from the setpoint it can learn to hold, instead of crashing for the first half-million
    steps from the full distribution. It is a function of the step count, so a resumed run continues it; the
    evaluation env always runs the full distribution. YAML: ``curriculum: {start: 0.1, until: 0.5}``.

    With ``final`` and ``final_from`` the scale drops to ``final`` from ``final_from`` × the timesteps on: a
    precision phase, optionally at a constant ``final_learning_rate`` (instead of the run's schedule, which has
    decayed by then). The intent: episodes from the full distribution spend their first seconds on the
    approach, whose large advantages may drown the small ones of the last centimetres of the hold, while
    near-setpoint episodes give the whole batch to the hold, which sets the final error (what it buys on the
    shipped recipe is measured in docs/learning.md). YAML: ``curriculum: {start: 0.1, until: 0.25, final: 0.1,
    final_from: 0.85, final_learning_rate: 0.0001}``.

    Attributes:
        start: Scale at the first step, in [0, 1].
        until: Fraction of the run's timesteps at which the scale reaches 1, in (0, 1].
        final: Scale of the precision phase, in [0, 1] (``None``: no precision phase).
        final_from: Fraction of the run's timesteps at which the precision phase begins, in (``until``, 1).
        final_learning_rate: Constant learning rate of the precision phase, > 0 (``None``: the run's schedule).
    """

    start: float
    until: float
    final: float | None = None
    final_from: float | None = None
    final_learning_rate: float | None = None

    def __post_init__(self) -> None:
        if (self.final is None) != (self.final_from is None):
            raise ValueError("curriculum.final and curriculum.final_from must be given together")
        if self.final_learning_rate is not None:
            if self.final is None:
                raise ValueError("curriculum.final_learning_rate needs a precision phase (final and final_from)")
            _check_in("final_learning_rate", self.final_learning_rate, "(", 0.0, math.inf, ")")
        _check_in("start", self.start, "[", 0.0, 1.0, "]")
        _check_in("until", self.until, "(", 0.0, 1.0, "]")
        if self.final is not None:
            _check_in("final", self.final, "[", 0.0, 1.0, "]")
            _check_in("final_from", self.final_from, "(", self.until, 1.0, ")")

    def record(self) -> dict[str, float]:
        """The ``curriculum`` entry of a run's ``config.yml``: the YAML entry's keys, as given."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    @classmethod
    def from_hyperparams(cls, raw: Any) -> Curriculum | None:
        """The curriculum of the YAML's ``curriculum:`` entry (``None``: no curriculum).

        Raises:
            ValueError: For a malformed entry, naming the key.
        """
        if raw is None:
            return None
        fields = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(raw, dict) or not {"start", "until"} <= set(raw) <= fields:
            raise ValueError(
                "curriculum must be a mapping with keys 'start' and 'until' (and for a precision phase 'final', "
                f"'final_from', optionally 'final_learning_rate'), got {raw!r}"
            )
        return cls(**raw)

    def in_final_phase(self, step: int, timesteps: int) -> bool:
        """Whether ``step`` of a run of ``timesteps`` steps lies in the precision phase."""
        return self.final is not None and step >= self.final_from * timesteps

    def scale(self, step: int, timesteps: int) -> float:
        """The initial-state scale at ``step`` of a run of ``timesteps`` steps."""
        if self.in_final_phase(step, timesteps):
            return self.final
        progress = min(1.0, step / max(1.0, self.until * timesteps))
        return self.start + (1.0 - self.start) * progress

    def apply(self, model: Any, step: int, timesteps: int) -> float:
        """Set the precision phase's learning rate on ``model`` where due; return the scale at ``step``."""
        if self.final_learning_rate is not None and self.in_final_phase(step, timesteps):
            rate = float(self.final_learning_rate)
            model.lr_schedule = lambda _progress_remaining: rate  # SB3 calls it before every update
        return self.scale(step, timesteps)

    def callback(self, timesteps: int) -> Any:
        """An SB3 callback setting the training env's scale (and the phase's learning rate) before each rollout."""
        from stable_baselines3.common.callbacks import BaseCallback

        curriculum = self

        class InitialStateCurriculum(BaseCallback):
            def _on_training_start(self) -> None:
                self._on_rollout_start()

            def _on_rollout_start(self) -> None:
                scale = curriculum.apply(self.model, self.num_timesteps, timesteps)
                self.training_env.set_attr("initial_state_scale", scale)
                self.logger.record("train/initial_state_scale", scale)

            def _on_step(self) -> bool:
                return True

        return InitialStateCurriculum()


#: Steps between evaluations where the recipe sets no ``eval_freq``.
DEFAULT_EVAL_FREQ = 20_000
#: First reset seed of the held-out episodes that choose the shipped snapshot (``select_best``): disjoint from
#: the final record's (10000..) and the benchmark's (:data:`rwvtol_gym.evaluation.BENCHMARK_SEED`, 50000..).
SELECTION_SEED = 20_000
#: Where a run keeps its best snapshot so far (``selection/steps_<N>/``) and, at the end, its record.
SELECTION_DIR, SELECTION_RECORD = "selection", "selection.json"


@dataclass(frozen=True)
class Selection:
    """Ship the run's best policy snapshot, judged on held-out episodes, instead of its last one.

    A PPO hover policy's steady offset wanders from update to update: on the five Hexacopter-Hover-v1 seeds the
    median final position error of the 8 progress episodes moved between 0.7 and 11 cm across the evaluations of
    one run, and the last evaluation was the best in none of the five. Every ``eval_freq`` steps the policy flies
    ``episodes`` episodes (reset seeds :data:`SELECTION_SEED` ..); the best by :meth:`score` is kept in
    ``selection/steps_<N>/`` and becomes the run's ``model.zip`` at the end, with ``selection.json`` saying which
    step it is and how long the run trained. The choice never sees the seeds of ``evaluation.json`` or of the
    benchmark. YAML: ``select_best: {episodes: 16}`` (or ``true`` for the default).

    Attributes:
        episodes: Held-out episodes per evaluation (≥ 1).
    """

    episodes: int = 16

    def __post_init__(self) -> None:
        if isinstance(self.episodes, bool) or not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(f"select_best.episodes must be an integer >= 1, got {self.episodes!r}")

    @classmethod
    def from_hyperparams(cls, raw: Any) -> Selection | None:
        """The selection of the YAML's ``select_best:`` entry (``None`` where absent or false).

        Raises:
            ValueError: For a malformed entry, naming the key.
        """
        if raw is None or raw is False:
            return None
        if raw is True:
            return cls()
        if not isinstance(raw, dict) or not set(raw) <= {"episodes"}:
            raise ValueError(f"select_best must be true or a mapping with the key 'episodes', got {raw!r}")
        return cls(**raw)

    def record(self, eval_freq: int) -> dict[str, int]:
        """The ``select_best`` entry of a run's ``config.yml``: the episode count and the evaluation interval."""
        return {"episodes": self.episodes, "eval_freq": int(eval_freq)}

    @property
    def seeds(self) -> list[int]:
        """The held-out reset seeds."""
        return list(range(SELECTION_SEED, SELECTION_SEED + self.episodes))

    @staticmethod
    def score(record: dict[str, Any]) -> tuple[float, float, float, float]:
        """The ordering key of a snapshot's record (greater is better).

        First the mean grade of an episode, 2 for a strict success, 1 for a loose one only, 0 for a failure (the
        sum of the two rates); then the strict rate, −median final position error and −median final attitude
        error. With strict success alone first (until 2026-12-20) TD3 Helicopter-Hover seed 3 shipped its
        350k-step snapshot (held-out success 62.5 %, strict 31 %) over the later ones with 100 % (strict 0 %):
        a few strict episodes outranked six failures in 16.
        """
        return (
            record["strict_success"] + record["success"],
            record["strict_success"],
            -record["final_position_error"],
            -record["final_attitude_error"],
        )


def best_snapshot(out: Path) -> tuple[Path, dict[str, Any]] | None:
    """The newest complete snapshot ``out/selection/steps_<N>/`` and its ``score.json``, or ``None``."""
    found = []
    directory = Path(out) / SELECTION_DIR
    if directory.is_dir():
        for p in directory.iterdir():
            if re.fullmatch(rf"{CHECKPOINT_PREFIX}\d+", p.name) and (p / "score.json").is_file():
                found.append((int(p.name[len(CHECKPOINT_PREFIX) :]), p))
    for _, p in sorted(found, reverse=True):
        try:
            return p, json.loads((p / "score.json").read_text())
        except (OSError, ValueError):
            continue
    return None


def trained_timesteps(run_dir: str | Path) -> int | None:
    """How many steps the run in ``run_dir`` trained: its ``model.zip``'s, or, for a run that shipped a selected
    snapshot, the count in ``selection.json`` (``None`` where neither can be read)."""
    run_dir = Path(run_dir)
    try:
        return int(json.loads((run_dir / SELECTION_RECORD).read_text())["trained_timesteps"])
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return model_timesteps(run_dir / "model.zip") if (run_dir / "model.zip").is_file() else None


def _keep_snapshots_up_to(out: Path, steps: int) -> None:
    """Drop the selection snapshots taken after ``steps`` (the part of a resumed run that is redone; all of them,
    with ``steps`` −1, for a fresh run), and a ``selection.json`` of an earlier end."""
    (Path(out) / SELECTION_RECORD).unlink(missing_ok=True)
    directory = Path(out) / SELECTION_DIR
    if directory.is_dir():
        for p in directory.iterdir():
            if re.fullmatch(rf"{CHECKPOINT_PREFIX}\d+", p.name) and int(p.name[len(CHECKPOINT_PREFIX) :]) > steps:
                shutil.rmtree(p)


def _ship_snapshot(snapshot: Path, out: Path, trained: int, score: dict[str, Any]) -> None:
    """Make a selection snapshot the run's ``model.zip`` (+ statistics), and record the choice."""
    for name in ("vecnormalize.pkl", "model.zip"):  # statistics first, as save_run
        if (snapshot / name).is_file():
            _atomic_save(lambda tmp, src=snapshot / name: shutil.copyfile(src, tmp), out / name)
    record = {"selected_timesteps": score["timesteps"], "trained_timesteps": int(trained), "score": score}
    _atomic_write_text(out / SELECTION_RECORD, json.dumps(record, indent=2) + "\n")


def load_hyperparams(path: str | Path, env_id: str, algo: str) -> dict[str, Any]:
    """Hyperparameters for ``env_id`` from a YAML file keyed by env id, on top of its ``default:`` entry.

    Raises:
        FileNotFoundError: If the file does not exist.
        ValueError: For an unknown key (the message names it and lists the allowed ones).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"hyperparameter file not found: {path}")
    with path.open() as fh:
        table = yaml.safe_load(fh) or {}
    if not isinstance(table, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to hyperparameters")
    hp = dict(table.get("default") or {}) | dict(table.get(env_id) or {})
    allowed = ALGO_KWARGS[algo] | RUN_KEYS
    unknown = sorted(set(hp) - allowed)
    if unknown:
        raise ValueError(f"{path}: unknown hyperparameter(s) {unknown} for {algo}; allowed: {sorted(allowed)}")
    return hp


#: The asymmetric actor-critic policy (in ``rwvtol_gym.actor_critic``) of each algorithm that has one.
PRIVILEGED_CRITIC_POLICIES = {"ppo": "PrivilegedCriticPolicy", "td3": "PrivilegedCriticTD3Policy"}


def policy_class_name(config: dict[str, Any]) -> str:
    """The policy class a run's ``config.yml`` trained: the algorithm's ``PRIVILEGED_CRITIC_POLICIES`` entry
    where its ``policy_kwargs`` hide blocks from the actor, else the recorded ``policy`` (the recipe's name, as
    the zoo writes it)."""
    if "actor_hidden" in ((config.get("hyperparams") or {}).get("policy_kwargs") or {}):
        return PRIVILEGED_CRITIC_POLICIES[str(config.get("algo", "ppo"))]
    return str(config.get("policy", "MlpPolicy"))


def actor_hidden_columns(names: Any, layout: dict[str, slice]) -> list[int]:
    """The observation columns of the blocks ``names`` (a recipe's ``policy_kwargs.actor_hidden``).

    Raises:
        ValueError: For an entry that is not a block of the env's observation, naming the blocks there are.
    """
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ValueError(
            f"policy_kwargs.actor_hidden must be a non-empty list of observation block names, got {names!r}"
        )
    unknown = [n for n in names if n not in layout]
    if unknown:
        raise ValueError(f"policy_kwargs.actor_hidden: no observation block {unknown}; the env has {sorted(layout)}")
    return [i for n in names for i in range(layout[n].start, layout[n].stop)]


def resolve_policy(
    algo: str, policy: str, raw_kwargs: dict[str, Any] | None, layout: dict[str, slice], frame_stack: int = 1
) -> tuple[Any, dict[str, Any]]:
    """The SB3 policy (a name or class) and its keyword arguments for a recipe's ``policy`` and ``policy_kwargs``.

    ``policy_kwargs.actor_hidden`` (observation block names, ``layout`` the env's) makes it
    :class:`~rwvtol_gym.actor_critic.PrivilegedCriticPolicy`, the blocks' columns hidden from the actor.

    Raises:
        ValueError: For ``actor_hidden`` with another algorithm, policy or ``frame_stack > 1``, or a bad entry.
    """
    kwargs = _policy_kwargs(raw_kwargs)
    if "actor_hidden" not in kwargs:
        return policy, kwargs
    # An asymmetric actor-critic: the actor does not see the named observation blocks, the critic does.
    if algo not in PRIVILEGED_CRITIC_POLICIES or policy != "MlpPolicy" or frame_stack > 1:
        raise ValueError(
            f"policy_kwargs.actor_hidden needs algo {' or '.join(PRIVILEGED_CRITIC_POLICIES)}, policy MlpPolicy "
            "and frame_stack 1"
        )
    from rwvtol_gym import actor_critic

    policy_class = getattr(actor_critic, PRIVILEGED_CRITIC_POLICIES[algo])
    return policy_class, kwargs | {"actor_hidden": actor_hidden_columns(kwargs["actor_hidden"], layout)}


def _policy_kwargs(raw: dict[str, Any] | None) -> dict[str, Any]:
    import torch

    kwargs = dict(raw or {})
    if "activation_fn" in kwargs:
        name = kwargs["activation_fn"]
        if name not in ACTIVATIONS:
            raise ValueError(f"policy_kwargs.activation_fn must be one of {sorted(ACTIVATIONS)}, got {name!r}")
        kwargs["activation_fn"] = getattr(torch.nn, ACTIVATIONS[name])
    return kwargs


def learning_rate(value: float | str) -> Any:
    """A learning rate from the YAML: a number, or ``"linear_X"`` for X decaying linearly to 0 over training.

    Raises:
        ValueError: For a string of another form, naming it.
    """
    if isinstance(value, str):
        prefix = "linear_"
        try:
            if not value.startswith(prefix):
                raise ValueError
            initial = float(value[len(prefix) :])
        except ValueError:
            raise ValueError(f"learning_rate must be a number or 'linear_<number>', got {value!r}") from None
        # SB3 calls the schedule with the remaining progress, 1 at the start and 0 at the end.
        return lambda progress_remaining: progress_remaining * initial
    return float(value)


_TMP = ".tmp-"
# Hidden temporaries a killed run leaves: ours (".<name>.tmp-<32 hex>..."), and those of the mkstemp-based
# writer before it (".model*.zip.<8 chars>.zip", ".vecnormalize*.pkl.<8 chars>.pkl").
_LEFTOVER = re.compile(
    rf"^\..+{re.escape(_TMP)}[0-9a-f]{{32}}(\.\w+)?$|^\.(model|vecnormalize)[^/]*\.(zip|pkl)\.[a-z0-9_]{{8}}\.(zip|pkl)$"
)
CHECKPOINT_PREFIX = "steps_"


def _tmp_path(path: Path) -> Path:
    """A hidden, unique sibling of ``path`` with the same suffix (SB3 appends ".zip" to a name without it)."""
    return path.with_name(f".{path.name}{_TMP}{uuid.uuid4().hex}{path.suffix}")


def _atomic_save(save_fn: Callable[[str], Any], path: Path) -> None:
    """Write through ``save_fn(tmp_path)`` then rename, so a crash never leaves a half-written file.

    ``save_fn`` creates the temporary file itself (no ``mkstemp``, whose mode 0600 would stick to the file),
    so the file gets the umask's permissions like any other.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_path(path)
    try:
        save_fn(str(tmp))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _atomic_write_text(path: Path, text: str) -> None:
    _atomic_save(lambda tmp: Path(tmp).write_text(text), path)


def _remove_leftovers(out: Path) -> list[Path]:
    """Remove the hidden temporary files and checkpoint directories that a killed run left in ``out``."""
    removed = []
    for directory in (out, out / "checkpoints", out / SELECTION_DIR):
        if not directory.is_dir():
            continue
        for p in directory.iterdir():
            if _LEFTOVER.match(p.name):
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p)
                else:
                    p.unlink()
                removed.append(p)
    return removed


def algo_class(algo: str) -> Any:
    """The SB3 (or SB3-contrib) class of an algorithm name of :data:`ALGOS`."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    if algo in ("tqc", "crossq", "recurrentppo"):
        import sb3_contrib

        return {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ, "recurrentppo": sb3_contrib.RecurrentPPO}[algo]
    import stable_baselines3

    return getattr(stable_baselines3, algo.upper())


def _load_model(Algo: Any, path: Path, **kwargs: Any) -> Any:
    """``Algo.load(path)`` on the CPU, without SB3's spurious n-step warning.

    A model trained with ``n_steps > 1`` saves ``replay_buffer_class=NStepReplayBuffer`` with the n-step settings
    in its ``replay_buffer_kwargs``; reloading it then warns that ``n_steps`` "is ignored because a custom
    replay_buffer_class was passed", although the reloaded buffer is the n-step one.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored because a custom `replay_buffer_class`")
        return Algo.load(str(path), device="cpu", **kwargs)


def _frame_stack(value: Any) -> int:
    """The ``frame_stack`` of a recipe or ``config.yml`` (an integer ≥ 1); ``ValueError`` naming it otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"frame_stack must be an integer >= 1, got {value!r}")
    return value


def _train_episode_steps(value: Any) -> int | None:
    """The ``train_episode_steps`` of a recipe (``None`` or an integer ≥ 1); ``ValueError`` naming it otherwise."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
        raise ValueError(f"train_episode_steps must be an integer >= 1 (control steps), got {value!r}")
    return value


def _make_env(cfg: TrainConfig, n_envs: int, seed: int, max_episode_steps: int | None = None) -> Any:
    """The batched env of a run, in VecMonitor; ``max_episode_steps`` overrides the registered episode length."""
    from stable_baselines3.common.vec_env import VecMonitor

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    length = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    return VecMonitor(make_sb3_vec_env(cfg.env_id, n_envs=n_envs, seed=seed, **cfg.env_kwargs, **length))


def _run_normalizes(out: Path) -> bool:
    """Whether the run in ``out`` uses VecNormalize, from its ``config.yml`` (``True`` when unknown: stricter)."""
    try:
        config = yaml.safe_load((out / "config.yml").read_text())
    except (OSError, yaml.YAMLError):
        return True
    return bool(config.get("normalize", True)) if isinstance(config, dict) else True


def model_timesteps(path: Path) -> int | None:
    """``num_timesteps`` recorded in an SB3 model file (its ``data`` entry), or ``None`` if unreadable."""
    try:
        with zipfile.ZipFile(path) as archive:
            return int(json.loads(archive.read("data"))["num_timesteps"])
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, TypeError):
        return None


def latest_checkpoint(out: Path) -> tuple[Path, Path | None] | None:
    """The newest complete ``(model, vecnormalize)`` pair of the run in ``out``, or ``None``.

    Candidates are the checkpoint directories ``checkpoints/steps_<N>/``, the flat pairs
    ``checkpoints/model_<N>_steps.zip`` + ``vecnormalize_<N>_steps.pkl`` of runs from before them, and the
    final ``model.zip`` + ``vecnormalize.pkl``, which wins only when it is newer than every checkpoint. A model
    without its statistics counts only for a run without VecNormalize (``config.yml``), and the second path is
    ``None`` then: a half-written pair never resumes with fresh statistics.
    """
    out = Path(out)
    normalizes = _run_normalizes(out)
    ckpts = out / "checkpoints"
    candidates: list[tuple[int, int, Path, Path]] = []  # (steps, precedence at a tie, model, statistics)
    if ckpts.is_dir():
        for p in ckpts.iterdir():
            if p.is_dir() and re.fullmatch(rf"{CHECKPOINT_PREFIX}\d+", p.name):
                candidates.append((int(p.name[len(CHECKPOINT_PREFIX) :]), 2, p / "model.zip", p / "vecnormalize.pkl"))
            elif m := re.fullmatch(r"model_(\d+)_steps\.zip", p.name):
                candidates.append((int(m[1]), 1, p, p.with_name(f"vecnormalize_{m[1]}_steps.pkl")))
    final_steps = model_timesteps(out / "model.zip") if (out / "model.zip").is_file() else None
    if final_steps is not None:
        candidates.append((final_steps, 0, out / "model.zip", out / "vecnormalize.pkl"))
    for _, _, model, norm in sorted(candidates, key=lambda c: c[:2], reverse=True):
        if not model.is_file():
            continue
        if norm.is_file():
            return model, norm
        if not normalizes:
            return model, None
    return None


def _has_checkpoints(out: Path) -> bool:
    ckpts = out / "checkpoints"
    return ckpts.is_dir() and any(
        re.fullmatch(rf"{CHECKPOINT_PREFIX}\d+|model_\d+_steps\.zip", p.name) for p in ckpts.iterdir()
    )


def save_checkpoint(model: Any, out: Path) -> Path:
    """Save ``model`` (and its VecNormalize statistics) as the checkpoint ``out/checkpoints/steps_<N>``.

    Both files go into a hidden directory that is renamed into place, so the checkpoint exists whole or not at
    all. A checkpoint of the same step that already exists is kept (the same step is the same model: see
    :func:`train`, which skips the periodic checkpoint where the final one follows).

    Returns:
        The checkpoint directory.
    """
    return _save_snapshot(model, Path(out) / "checkpoints" / f"{CHECKPOINT_PREFIX}{model.num_timesteps}")


def _save_snapshot(model: Any, final: Path, extra: dict[str, str] | None = None) -> Path:
    """``model`` (+ statistics, + ``extra`` text files) as the directory ``final``, whole or not at all."""
    tmp = _tmp_path(final)
    tmp.mkdir(parents=True)  # plain mkdir, not mkdtemp (mode 0700): the umask's permissions
    try:
        save_run(model, tmp)
        for name, text in (extra or {}).items():
            (tmp / name).write_text(text)
        if not final.exists():
            os.rename(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return final


def _trim_progress(path: Path, steps: int) -> list[str]:
    """Cut SB3's ``progress.csv`` after the row of step ``steps`` (atomically); returns its column names.

    The rows past the resumed step belong to the part of the run that is redone; a last line without its
    newline (or with too few fields) was cut by a kill and goes too. A log without a step column raises
    ``ValueError``.
    """
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    if not lines or not lines[0].endswith("\n"):
        return []
    keys = lines[0].rstrip("\n").split(",")
    if "time/total_timesteps" not in keys:
        raise ValueError(f"{path}: no time/total_timesteps column; cannot resume its log (move it away)")
    column = keys.index("time/total_timesteps")
    kept = [lines[0]]
    for line in lines[1:]:
        fields = next(csv.reader([line]), [])
        if not line.endswith("\n") or len(fields) != len(keys):
            break
        try:
            if fields[column] != "" and float(fields[column]) > steps:
                break
        except ValueError:  # a damaged row: the log is kept up to it
            break
        kept.append(line)
    if len(kept) < len(lines):
        _atomic_write_text(path, "".join(kept))
    return keys


def _evaluation_history(path: Path, steps: int) -> dict[str, list[Any]]:
    """The entries of SB3's ``evaluations.npz`` up to step ``steps``, as EvalCallback's lists."""
    try:
        with np.load(path) as data:
            keep = np.asarray(data["timesteps"]) <= steps
            history = {"timesteps": [int(t) for t in np.asarray(data["timesteps"])[keep]]}
            for key in ("results", "ep_lengths", "successes"):
                if key in data.files:
                    history[key] = np.asarray(data[key])[keep].tolist()
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"{path}: unreadable evaluation record ({exc}); move it away to resume") from exc
    return history


def _check_same_run(
    out: Path, cfg: TrainConfig, normalize: Any, frame_stack: int = 1, train_episode_steps: int | None = None
) -> None:
    """Raise ``ValueError`` where a resume would continue the run in ``out`` with other settings.

    A resume without ``--params`` of a run trained with it would otherwise train the model on another airframe
    and overwrite ``config.yml`` with the wrong env kwargs.
    """
    path = out / "config.yml"
    if not path.is_file():
        return  # a run killed before its config was written: nothing to compare
    previous = _read_config(path)
    # compared as YAML stores them (tuples become lists)
    current = yaml.safe_load(
        yaml.safe_dump(
            {
                "algo": cfg.algo,
                "env_id": cfg.env_id,
                "env_kwargs": cfg.env_kwargs,
                "normalize": normalize,
                "frame_stack": frame_stack,
                "train_episode_steps": train_episode_steps,
            }
        )
    )
    for key, value in current.items():
        if key not in previous:
            continue
        before = (previous[key] or {}) if key == "env_kwargs" else previous[key]  # older runs wrote None
        if before != value:
            raise ValueError(
                f"--resume: {path} has {key}={previous[key]!r}, but this run asks for {value!r}; "
                "resume with the run's settings or train into another directory"
            )


def _read_config(path: Path) -> dict[str, Any]:
    """A run's ``config.yml`` as a mapping with a valid ``algo``; ``ValueError`` naming the file otherwise."""
    try:
        config = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({' '.join(str(exc).split())})") from exc
    if not isinstance(config, dict):
        raise ValueError(f"{path}: expected a mapping of run settings, got {type(config).__name__}")
    if "algo" not in config:
        raise ValueError(f"{path}: no 'algo' entry (one of {list(ALGOS)})")
    if config["algo"] not in ALGOS:
        raise ValueError(f"{path}: algo must be one of {list(ALGOS)}, got {config['algo']!r}")
    return config


@contextlib.contextmanager
def _sigint_sets(flag: threading.Event) -> Iterator[None]:
    """While inside, the first SIGINT sets ``flag`` instead of raising; a second one raises at once.

    Only in the main thread (the only one that receives signals), and not where SIGINT is ignored.
    """
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or previous in (signal.SIG_IGN, None):
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        flag.set()
        signal.signal(signal.SIGINT, previous)

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def train(cfg: TrainConfig) -> Path:
    """Train (or resume) an agent; returns the run directory. See the module docstring for its contents.

    Raises:
        ValueError: For an unknown env id or algo, a resume with another algo, env id or env kwargs than the
            run's, or a fresh run into a directory that holds checkpoints.
        FileNotFoundError: For ``resume`` where ``out`` holds no complete checkpoint and no final model.
        KeyboardInterrupt: On SIGINT, after saving a checkpoint (the message names it).
    """
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
    from stable_baselines3.common.logger import CSVOutputFormat, Logger, make_output_format
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    if cfg.env_id not in gym.registry:
        raise ValueError(f"unknown env id {cfg.env_id!r}; registered rwvtol ids: {list(rwvtol_gym.ENV_IDS)}")
    Algo = algo_class(cfg.algo)
    if "action_smoothness" in cfg.hyperparams:
        if cfg.algo != "td3":
            raise ValueError(f"action_smoothness (CAPS) needs algo td3, got {cfg.algo!r}")
        from rwvtol_gym.smooth_td3 import SmoothTD3  # TD3 with the CAPS terms in its actor loss

        Algo = SmoothTD3
    import torch

    torch.set_num_threads(max(1, cfg.threads))
    hp = dict(cfg.hyperparams)
    out = Path(cfg.out)
    normalize = hp.pop("normalize", True)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    action_noise = hp.pop("action_noise", None)
    eval_freq = int(hp.pop("eval_freq", DEFAULT_EVAL_FREQ))
    checkpoint_freq = int(hp.pop("checkpoint_freq", 50_000))
    policy = hp.pop("policy", "MlpLstmPolicy" if cfg.algo == "recurrentppo" else "MlpPolicy")
    frame_stack = _frame_stack(hp.pop("frame_stack", 1))
    if frame_stack > 1 and normalize and cfg.algo not in ON_POLICY:
        # SB3's off-policy algorithms store VecNormalize's raw observations (get_original_obs) in their replay
        # buffer; VecNormalize sits inside the stack (below), so those are one frame wide, not the stack.
        raise ValueError(
            f"frame_stack > 1 with normalize needs an on-policy algorithm ({', '.join(ON_POLICY)}), got "
            f"{cfg.algo!r}: the off-policy replay buffer stores the unnormalised observations, which are not stacked"
        )
    train_episode_steps = _train_episode_steps(hp.pop("train_episode_steps", None))
    curriculum = Curriculum.from_hyperparams(hp.pop("curriculum", None))
    selection = Selection.from_hyperparams(hp.pop("select_best", None))
    # env keyword arguments from the YAML (e.g. reward weights), overridden by the command line's; a copy of
    # the config, so the caller's object stays as it was given
    cfg = dataclasses.replace(cfg, env_kwargs=dict(hp.pop("env_kwargs", None) or {}) | dict(cfg.env_kwargs))
    hp.pop("n_timesteps", None)
    hp.pop("n_envs", None)

    out.mkdir(parents=True, exist_ok=True)
    _remove_leftovers(out)
    resume_from = None
    if cfg.resume:
        resume_from = latest_checkpoint(out)
        if resume_from is None:
            raise FileNotFoundError(f"--resume: no complete checkpoint and no final model in {out}")
        _check_same_run(out, cfg, normalize, frame_stack, train_episode_steps)
    elif _has_checkpoints(out):
        raise ValueError(
            f"{out} holds checkpoints of an earlier run: resume it (--resume) or train into another directory"
        )
    venv = _make_env(cfg, cfg.n_envs, cfg.seed, train_episode_steps)
    eval_env = _make_env(cfg, 8, cfg.seed + 1_000_000)
    layout = venv.get_attr("observation_layout")[0]
    policy_class, policy_kwargs = resolve_policy(cfg.algo, policy, hp.get("policy_kwargs"), layout, frame_stack)
    if normalize:
        if resume_from is not None and resume_from[1] is not None:
            venv = VecNormalize.load(str(resume_from[1]), venv)
        else:
            venv = VecNormalize(venv, **({"gamma": hp.get("gamma", 0.99)} | norm_kwargs))
        eval_env = VecNormalize(eval_env, **(norm_kwargs | {"training": False, "norm_reward": False}))
    if frame_stack > 1:
        # Stacked after normalising (the zoo's order): the statistics stay one per observed quantity, of the
        # env's width (what load_agent checks), and the zero padding of an episode's first stack is the mean
        # observation, not a raw zero (0 rad/s rotor speeds) that would also enter the statistics.
        venv, eval_env = VecFrameStack(venv, frame_stack), VecFrameStack(eval_env, frame_stack)

    if resume_from is not None:
        model = _load_model(Algo, resume_from[0], env=venv)
    else:
        kwargs = {k: v for k, v in hp.items() if k != "policy_kwargs"}
        kwargs["learning_rate"] = learning_rate(hp.get("learning_rate", 3e-4))
        if action_noise is not None:
            sigma = float(action_noise.get("sigma", 0.1))
            n_act = venv.action_space.shape[0]
            kwargs["action_noise"] = NormalActionNoise(np.zeros(n_act), sigma * np.ones(n_act))
        model = Algo(
            policy_class,
            venv,
            seed=cfg.seed,
            device="cpu",
            tensorboard_log=None,
            policy_kwargs=policy_kwargs,
            **kwargs,
        )
    resumed_at = model.num_timesteps if resume_from is not None else None
    _keep_snapshots_up_to(out, resumed_at if resumed_at is not None else -1)
    progress = out / "progress.csv"
    keys = _trim_progress(progress, resumed_at) if resumed_at is not None and progress.is_file() else []

    class AppendingCSV(CSVOutputFormat):
        """SB3's CSV log continuing the resumed run's file (SB3 opens it with "w+", which would erase it)."""

        def __init__(self) -> None:
            self.file = progress.open("r+")
            self.file.seek(0, os.SEEK_END)
            self.keys, self.separator, self.quotechar = list(keys), ",", '"'

    formats = [AppendingCSV() if keys else CSVOutputFormat(str(progress)), make_output_format("tensorboard", str(out))]
    if model.verbose:
        formats.append(make_output_format("stdout", str(out)))
    model.set_logger(Logger(str(out), formats))

    interrupted = threading.Event()
    HarnessProgress = _harness_progress_callback()

    class Checkpoint(BaseCallback):
        """Checkpoints every ``checkpoint_freq`` steps (for --resume); stops training after a SIGINT."""

        def __init__(self) -> None:
            super().__init__()
            self.next_at = (model.num_timesteps // checkpoint_freq + 1) * checkpoint_freq

        def _on_step(self) -> bool:
            if interrupted.is_set():
                return False  # the checkpoint follows once learn() has returned
            # At the last step the final checkpoint follows, with the update that comes after this call.
            if self.next_at <= self.num_timesteps < cfg.timesteps:
                self.next_at = (self.num_timesteps // checkpoint_freq + 1) * checkpoint_freq
                save_checkpoint(model, out)
            return True

    class Evaluation(EvalCallback):
        """SB3's periodic evaluation, continuing a resumed run's record and replacing the file atomically."""

        def _on_step(self) -> bool:
            done = len(self.evaluations_timesteps)
            result = super()._on_step()
            if len(self.evaluations_timesteps) > done:  # np.savez wrote the record to the temporary name
                os.replace(self.log_path, out / "evaluations.npz")
            return result

    evaluator = Evaluation(
        eval_env,
        n_eval_episodes=8,
        eval_freq=max(1, eval_freq // cfg.n_envs),
        log_path=str(out),
        best_model_save_path=None,
        deterministic=True,
        verbose=0,
    )
    evaluator.log_path = str(_tmp_path(out / "evaluations.npz"))
    if resumed_at is not None and (out / "evaluations.npz").is_file():
        history = _evaluation_history(out / "evaluations.npz", resumed_at)
        evaluator.evaluations_timesteps = history["timesteps"]
        evaluator.evaluations_results = history.get("results", [])
        evaluator.evaluations_length = history.get("ep_lengths", [])
        evaluator.evaluations_successes = history.get("successes", [])
    config = {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "env_kwargs": cfg.env_kwargs,
        "seed": cfg.seed,
        "n_envs": cfg.n_envs,
        "timesteps": cfg.timesteps,
        "normalize": normalize,
        "action_noise": action_noise,
        "policy": policy,
        "frame_stack": frame_stack,
        "train_episode_steps": train_episode_steps,
        "hyperparams": hp,
        "curriculum": curriculum.record() if curriculum else None,
        # with the evaluation interval: it sets the candidates, so it belongs to the recipe of the shipped model
        "select_best": selection.record(eval_freq) if selection else None,
    }
    _atomic_write_text(out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    progress_callback = HarnessProgress(cfg.env_id, cfg.env_kwargs, eval_freq, out, selection)
    with (out / "command.txt").open("a") as fh:
        fh.write(" ".join(shlex.quote(a) for a in sys.argv) + "\n")
    remaining = max(0, cfg.timesteps - model.num_timesteps)
    if remaining > 0:
        # it would describe the model this run replaces (and would mark an unfinished run as finished)
        (out / "evaluation.json").unlink(missing_ok=True)
        with _sigint_sets(interrupted):
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(
                    ([curriculum.callback(cfg.timesteps)] if curriculum else [])
                    + [Checkpoint(), evaluator, progress_callback]
                ),
                reset_num_timesteps=resume_from is None,
                progress_bar=cfg.progress_bar,
            )
        if selection is not None and not interrupted.is_set() and progress_callback.last_at != model.num_timesteps:
            # the policy after the last update is a candidate too
            progress_callback.evaluate_now(write_row=True)
    model.logger.close()  # flushes the tensorboard events
    checkpoint = save_checkpoint(model, out)
    if interrupted.is_set():
        venv.close()
        eval_env.close()
        raise KeyboardInterrupt(
            f"interrupted at step {model.num_timesteps}: saved the checkpoint {checkpoint} (continue with --resume)"
        )
    best = best_snapshot(out) if selection else None
    if best is None:
        save_run(model, out)
    else:
        _ship_snapshot(best[0], out, trained=model.num_timesteps, score=best[1])
    plot_learning_curve(out)
    venv.close()
    eval_env.close()
    if cfg.eval_episodes > 0:
        write_evaluation(out, cfg.eval_episodes)
    return out


#: Episodes (reset seeds 10000..) of the harness evaluation logged during training; the final record uses more.
PROGRESS_EPISODES = 8


def _harness_progress_callback() -> type:
    from stable_baselines3.common.callbacks import BaseCallback

    class HarnessProgress(BaseCallback):
        """Every ``eval_freq`` steps, the harness's precision metrics of the current policy into ``progress.csv``.

        SB3's EvalCallback logs only the mean return, which does not say whether an agent is 1 cm or 5 cm off.
        This logs ``eval/success``, ``eval/strict_success``, ``eval/final_position_error`` (median over the
        episodes) and ``eval/final_attitude_error`` (median) on :data:`PROGRESS_EPISODES` fixed episodes, so the
        time to reach a precision target can be read from the learning curve (``time/time_elapsed``).
        """

        def __init__(
            self,
            env_id: str,
            env_kwargs: dict[str, Any],
            every: int,
            out: Path | None = None,
            selection: Selection | None = None,
        ) -> None:
            super().__init__()
            self.env_id, self.env_kwargs, self.every = env_id, env_kwargs, max(1, int(every))
            self.out, self.selection = out, selection
            self.seeds = selection.seeds if selection else list(range(10_000, 10_000 + PROGRESS_EPISODES))
            self.next_at, self.last_at = 0, -1
            self.best: tuple[float, ...] | None = None

        def _on_training_start(self) -> None:
            self.next_at = (self.num_timesteps // self.every + 1) * self.every
            found = best_snapshot(self.out) if self.selection and self.out is not None else None
            self.best = Selection.score(found[1]) if found else None

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next_at:
                return True
            self.next_at = (self.num_timesteps // self.every + 1) * self.every
            self.evaluate_now()
            return True

        def evaluate_now(self, write_row: bool = False) -> None:
            """Evaluate the current policy, log it and (with a selection) keep it if it is the best so far.

            Args:
                write_row: Write the log row now, with this step and time (after training, when no rollout
                    follows). An off-policy algorithm always does: it writes its rows only every few episodes
                    and not after its last step, so its evaluations would otherwise share a later row's step and
                    time, or be lost at the end. An on-policy one writes a row at the end of every rollout,
                    which carries the evaluation of that rollout.
            """
            from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

            from rwvtol_gym.evaluation import aggregate, evaluate

            self.num_timesteps = self.last_at = self.model.num_timesteps
            agent = training_agent(self.model)
            agg = aggregate(evaluate(agent, self.env_id, self.seeds, env_kwargs=self.env_kwargs))
            record = {
                "timesteps": int(self.num_timesteps),
                "success": agg["success_rate"],
                "strict_success": agg["strict_success_rate"],
                "final_position_error": agg["final_position_error"]["median"],
                "final_attitude_error": agg["final_attitude_error"]["median"],
            }
            for key in ("success", "strict_success", "final_position_error", "final_attitude_error"):
                self.logger.record(f"eval/{key}", record[key])
            if write_row or not isinstance(self.model, OnPolicyAlgorithm):
                # the step and time as SB3 logs them (whole seconds since this learn() call began)
                elapsed = (time.time_ns() - self.model.start_time) / 1e9
                self.logger.record("time/total_timesteps", int(self.num_timesteps), exclude="tensorboard")
                self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
                self.logger.dump(self.num_timesteps)
            if self.selection is not None and self.out is not None:
                score = Selection.score(record)
                if self.best is None or score > self.best:
                    self._keep(record | {"seeds": [self.seeds[0], self.seeds[-1]]})
                    self.best = score

        def _keep(self, record: dict[str, Any]) -> None:
            """Save the current policy as the best snapshot, then remove the older ones."""
            directory = self.out / SELECTION_DIR
            name = f"{CHECKPOINT_PREFIX}{self.num_timesteps}"
            _save_snapshot(self.model, directory / name, {"score.json": json.dumps(record, indent=2) + "\n"})
            for p in directory.iterdir():
                if p.name != name and re.fullmatch(rf"{CHECKPOINT_PREFIX}\d+", p.name):
                    shutil.rmtree(p)

    return HarnessProgress


def write_evaluation(run_dir: str | Path, episodes: int = 20) -> dict[str, Any]:
    """Score a run's agent with the harness on seeds 10000.. and write ``evaluation.json`` (returned).

    Also (re)writes the run's model card ``README.md`` from it (:func:`rwvtol_gym.hub.model_card`).

    The env gets the run's ``env_kwargs`` (e.g. its disturbances), as in training. Undefined metrics (a settle
    time that never came) are ``NaN`` in the returned record and ``null`` in the file.
    """
    from rwvtol_gym.evaluate import json_text
    from rwvtol_gym.evaluation import aggregate, evaluate, metrics_to_dicts

    run_dir = Path(run_dir)
    agent = load_agent(run_dir)
    seeds = list(range(10_000, 10_000 + episodes))
    metrics = evaluate(agent, agent.env_id, seeds, env_kwargs=agent.env_kwargs)
    record = {"env_id": agent.env_id, "seeds": seeds, "deterministic": True}
    record |= {"timesteps": int(agent.model.num_timesteps), "env_kwargs": agent.env_kwargs}
    record |= {"aggregate": aggregate(metrics), "episodes": metrics_to_dicts(metrics)}
    _atomic_write_text(run_dir / "evaluation.json", json_text(record, indent=2))
    # The model card (README.md) is generated from evaluation.json, so it is rewritten with it: a finished run
    # never carries a card with older figures.
    from rwvtol_gym.hub import CARD, model_card, read_run

    _atomic_write_text(run_dir / CARD, model_card(read_run(run_dir)))
    return record


def save_run(model: Any, directory: Path, tag: str | None = None) -> None:
    """Save the model and (if any) its VecNormalize statistics atomically into ``directory``.

    The statistics first, the model last: a kill in between leaves the older ``model.zip`` (short of the run's
    steps, so the run resumes from its final checkpoint), never a new model beside older statistics.
    """
    from stable_baselines3.common.vec_env import unwrap_vec_normalize

    venv = unwrap_vec_normalize(model.get_env())  # under a VecFrameStack where the run stacks
    if venv is not None:
        norm = "vecnormalize.pkl" if tag is None else f"vecnormalize_{tag}.pkl"
        _atomic_save(venv.save, directory / norm)
    name = "model.zip" if tag is None else f"model_{tag}.zip"
    _atomic_save(model.save, directory / name)


def plot_learning_curve(out: Path) -> Path | None:
    """``learning_curve.png`` from SB3's ``progress.csv`` (mean episode return against steps)."""
    import csv as csvlib

    parts = sorted(out.glob("progress.*.csv"), key=lambda p: int(p.suffixes[0][1:])) + [out / "progress.csv"]
    rows = []
    for part in parts:
        if part.exists():
            with part.open() as fh:
                rows += list(csvlib.DictReader(fh))
    pts = [
        (float(r["time/total_timesteps"]), float(r["rollout/ep_rew_mean"]))
        for r in rows
        if r.get("rollout/ep_rew_mean") not in (None, "") and r.get("time/total_timesteps") not in (None, "")
    ]
    if not pts:
        return None
    from rwvtol_gym.plotting import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    x, y = zip(*pts, strict=True)
    ax.plot(x, y)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean episode return")
    ax.grid(True, alpha=0.3)
    path = out / "learning_curve.png"
    _atomic_save(lambda tmp: fig.savefig(tmp, dpi=100, bbox_inches="tight"), path)
    plt.close(fig)
    return path


class AgentPolicy:
    """A trained SB3 agent as a :class:`~rwvtol_gym.evaluation.Predictor`, normalising observations itself.

    Args:
        model: The SB3 model.
        obs_rms: VecNormalize's observation statistics (``None``: no normalisation).
        clip_obs: VecNormalize's observation clip.
        epsilon: VecNormalize's epsilon.
        env_id: The env the agent was trained on (:func:`load_agent` sets it from ``config.yml``).
        env_kwargs: That env's keyword arguments in training, so that ``gym.make(agent.env_id,
            **agent.env_kwargs)`` is the training env (e.g. its disturbances or reward weights).
        source: The model file, named in errors.
        frame_stack: The ``K`` of a model trained inside ``VecFrameStack(VecNormalize(venv), K)``: the policy
            keeps each row's last ``K`` normalised observations as its state (:mod:`rwvtol_gym.history`), so
            its actions are those of the model inside the wrapper. 1: no history.

    Attributes:
        env_id: As given (``None`` when unknown).
        env_kwargs: As given (``{}`` when unknown).
        frame_stack: As given.

    Memory: the state that :meth:`predict` returns is the next call's ``state``, per row of the batch; a row
    whose ``episode_start`` is true forgets it (its history restarts, a recurrent model's LSTM state is zeroed).
    Without a history the state is the model's own (``None`` for a feed-forward model, the LSTM state of
    ``RecurrentPPO``); with one it is a :class:`~rwvtol_gym.history.HistoryState`.
    """

    def __init__(
        self,
        model: Any,
        obs_rms: Any = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        env_id: str | None = None,
        env_kwargs: dict[str, Any] | None = None,
        source: str | Path | None = None,
        frame_stack: int = 1,
    ) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.source = source
        self.frame_stack = _frame_stack(frame_stack)
        shape = tuple(model.observation_space.shape)
        if shape[-1] % self.frame_stack:
            raise ValueError(f"{source or 'agent'}: observation width {shape[-1]} is not {self.frame_stack} stacked")
        #: The shape of one env observation (the model's, divided by the history length).
        self.observation_shape = (*shape[:-1], shape[-1] // self.frame_stack)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the agent saw them in training."""
        if self.obs_rms is None:
            return obs
        z = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on raw env observations.

        Args:
            observation: One env observation or a batch ``(N, obs_dim)``.
            state: The state the previous call returned (``None`` at the first call: every row starts).
            episode_start: ``(N,)`` flags, true where ``observation`` is an episode's first: that row's memory
                restarts (see the class docstring). ``None``: no row starts (a fresh state aside).
            deterministic: Return the mean action.

        Returns:
            ``(action, state)``: the action(s) and the state to pass to the next call.

        Raises:
            ValueError: For observations of another width than the agent's (an agent of another vehicle),
                naming the model file and both shapes, or a history state of another batch.
        """
        observation = np.asarray(observation)
        expected = self.observation_shape
        if observation.shape[observation.ndim - len(expected) :] != expected:
            trained = f" ({self.env_id})" if self.env_id else ""
            raise ValueError(
                f"{self.source or 'agent'}: the agent{trained} takes observations of shape {expected} "
                f"(or a batch of them), got shape {observation.shape}: an env of another vehicle?"
            )
        if self.frame_stack == 1:
            return self.model.predict(
                self.normalize(observation),
                state=state,
                episode_start=episode_start,
                deterministic=deterministic,
            )
        single = observation.ndim == len(expected)
        batch = self.normalize(observation.reshape(-1, *expected))
        starts = None if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(-1)
        history = None if state is None else HistoryState(*state)
        stacks = stack_observations(
            None if history is None else history.observations,
            batch,
            starts,
            self.frame_stack,
            self.model.observation_space.dtype,
        )
        action, model_state = self.model.predict(
            stacks[0] if single else stacks,
            state=None if history is None else history.model_state,
            episode_start=episode_start,
            deterministic=deterministic,
        )
        return action, HistoryState(stacks, model_state)


def training_agent(model: Any) -> AgentPolicy:
    """The policy of a model in training, through its env's normalisation (frozen as of now) and frame stack."""
    from stable_baselines3.common.vec_env import VecFrameStack, unwrap_vec_normalize

    venv = model.get_env()
    norm = unwrap_vec_normalize(venv)
    frame_stack = venv.stacked_obs.n_stack if isinstance(venv, VecFrameStack) else 1
    stats = (norm.obs_rms, norm.clip_obs, norm.epsilon) if norm is not None else ()
    return AgentPolicy(model, *stats, frame_stack=frame_stack)


def load_agent(run_dir: str | Path) -> AgentPolicy:
    """Load a trained agent from a run directory (``model.zip``, ``config.yml`` and ``vecnormalize.pkl``).

    The agent carries its training env: ``gym.make(agent.env_id, **agent.env_kwargs)`` makes it (the run's
    ``env_id`` and ``env_kwargs`` from ``config.yml``). The agent of a run with ``frame_stack: K`` keeps its
    last K observations per episode as its ``predict`` state (:class:`AgentPolicy`).

    Raises:
        FileNotFoundError: If ``model.zip``, ``config.yml`` (or, for a run that normalised, ``vecnormalize.pkl``)
            is missing, naming the file.
        ValueError: If a file is corrupt or the files do not belong together (a model whose spaces are not
            those of the config's env, statistics of another width), naming the file and the problem.
    """
    import pickle

    run_dir = Path(run_dir)
    model_path, config_path = run_dir / "model.zip", run_dir / "config.yml"
    for p in (model_path, config_path):
        if not p.is_file():
            raise FileNotFoundError(f"agent file not found: {p}")
    config = _read_config(config_path)
    env_id, env_kwargs = config.get("env_id"), config.get("env_kwargs") or {}
    if env_id not in gym.registry:
        raise ValueError(f"{config_path}: env_id {env_id!r} is not a registered env id")
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{config_path}: env_kwargs must be a mapping, got {env_kwargs!r}")
    try:
        frame_stack = _frame_stack(config.get("frame_stack", 1))  # runs from before the key did not stack
    except ValueError as exc:
        raise ValueError(f"{config_path}: {exc}") from None
    Algo = algo_class(config["algo"])
    try:
        model = _load_model(Algo, model_path)
    except Exception as exc:  # a damaged zip fails anywhere in SB3's, torch's or pickle's code
        raise ValueError(f"corrupt agent model file {model_path}: {type(exc).__name__}: {exc}") from exc
    try:
        env = gym.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{config_path}: {env_id} rejects the run's env_kwargs {env_kwargs!r}: {exc}") from exc
    spaces = {"observation": env.observation_space.shape, "action": env.action_space.shape}
    env.close()
    # the model of a run that stacked K observations takes K of them side by side
    stacked = {"observation": (*spaces["observation"][:-1], frame_stack * spaces["observation"][-1])}
    for kind, shape in (spaces | stacked).items():
        trained = getattr(model, f"{kind}_space").shape
        if trained != shape:
            raise ValueError(
                f"{model_path}: the model's {kind} shape {trained} is not {shape} of {env_id} "
                f"(the env of {config_path}): the files are from different runs"
            )
    agent = {"env_id": env_id, "env_kwargs": env_kwargs, "source": model_path, "frame_stack": frame_stack}
    if not config.get("normalize", True):
        return AgentPolicy(model, **agent)
    norm_path = run_dir / "vecnormalize.pkl"
    if not norm_path.is_file():
        raise FileNotFoundError(f"agent file not found: {norm_path} (the run used VecNormalize)")
    try:
        with norm_path.open("rb") as fh:
            norm = pickle.load(fh)
        obs_rms, clip_obs, epsilon = norm.obs_rms, norm.clip_obs, norm.epsilon
    except Exception as exc:  # unpickling damaged bytes can raise almost anything
        raise ValueError(f"corrupt normalisation file {norm_path}: {type(exc).__name__}: {exc}") from exc
    if np.shape(obs_rms.mean) != spaces["observation"]:
        raise ValueError(
            f"{norm_path}: statistics of observations of shape {np.shape(obs_rms.mean)}, but {model_path} takes "
            f"{spaces['observation']}: the files are from different runs"
        )
    return AgentPolicy(model, obs_rms, clip_obs, epsilon, **agent)

"""Training of Stable-Baselines3 agents on the rwvtol envs, and loading them back as policies.

``train.py`` at the repository root is a thin command line over :func:`train`. A run directory holds::

    model.zip            the SB3 model (written atomically)
    vecnormalize.pkl     observation/return normalisation statistics (when ``normalize`` is on)
    config.yml           the resolved hyperparameters and run settings
    command.txt          the command line that produced the run
    progress.csv         SB3's training log (the learning curve), plus learning_curve.png
    evaluations.npz      SB3's periodic evaluation record
    evaluation.json      the harness's metrics on fixed seeds after training
    checkpoints/         periodic model + normalisation snapshots, for --resume
    events.out.tfevents* tensorboard logs (``tensorboard --logdir DIR``)

A resumed run keeps the earlier part of its log as ``progress.<k>.csv``; the learning curve joins them.
"""

from __future__ import annotations

import json
import os
import shlex
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import rwvtol_gym  # noqa: F401  (registers the ids)

ALGOS = ("ppo", "sac", "td3")

# Hyperparameter names accepted per algorithm (passed to the SB3 constructor), mapped explicitly: no eval.
_COMMON = {"learning_rate", "gamma", "policy_kwargs", "verbose", "seed", "device"}
ALGO_KWARGS = {
    "ppo": _COMMON
    | {"n_steps", "batch_size", "n_epochs", "gae_lambda", "clip_range", "ent_coef", "vf_coef", "max_grad_norm"},
    "sac": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "tau", "train_freq", "gradient_steps", "ent_coef"},
    "td3": _COMMON
    | {"buffer_size", "learning_starts", "batch_size", "tau", "train_freq", "gradient_steps", "policy_delay"},
}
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
}
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}


@dataclass
class TrainConfig:
    """Everything a training run needs.

    Attributes:
        algo: ``"ppo"``, ``"sac"`` or ``"td3"``.
        env_id: A registered ``rwvtol/*`` id.
        hyperparams: Resolved hyperparameters (see :func:`load_hyperparams`).
        timesteps: Total environment steps (overrides ``n_timesteps``).
        seed: Random seed.
        n_envs: Number of vehicles in the batched training env (overrides ``n_envs``).
        out: Run directory.
        resume: Continue from the latest checkpoint in ``out``.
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


def _atomic_save(save_fn: Any, path: Path) -> None:
    """Write through ``save_fn(tmp_path)`` then rename, so a crash never leaves a half-written file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        save_fn(tmp)
        # SB3 appends ".zip" when the name lacks it; the suffix above keeps it.
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _algo_class(algo: str) -> Any:
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    return classes[algo]


def _make_env(cfg: TrainConfig, n_envs: int, seed: int) -> Any:
    from stable_baselines3.common.vec_env import VecMonitor

    from rwvtol_gym.envs.sb3 import make_sb3_vec_env

    return VecMonitor(make_sb3_vec_env(cfg.env_id, n_envs=n_envs, seed=seed, **cfg.env_kwargs))


def latest_checkpoint(out: Path) -> tuple[Path, Path | None] | None:
    """The newest ``(model, vecnormalize)`` pair in ``out/checkpoints``, or ``None``."""
    ckpts = sorted((out / "checkpoints").glob("model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1]))
    if not ckpts:
        return None
    model = ckpts[-1]
    norm = model.with_name(model.stem.replace("model_", "vecnormalize_") + ".pkl")
    return model, (norm if norm.exists() else None)


def train(cfg: TrainConfig) -> Path:
    """Train (or resume) an agent; returns the run directory. See the module docstring for its contents."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import VecNormalize

    if cfg.env_id not in gym.registry:
        raise ValueError(f"unknown env id {cfg.env_id!r}; registered rwvtol ids: {list(rwvtol_gym.ENV_IDS)}")
    Algo = _algo_class(cfg.algo)
    import torch

    torch.set_num_threads(max(1, cfg.threads))
    hp = dict(cfg.hyperparams)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    normalize = hp.pop("normalize", True)
    norm_kwargs = normalize if isinstance(normalize, dict) else {}
    action_noise = hp.pop("action_noise", None)
    eval_freq = int(hp.pop("eval_freq", 20_000))
    checkpoint_freq = int(hp.pop("checkpoint_freq", 50_000))
    policy = hp.pop("policy", "MlpPolicy")
    # env keyword arguments from the YAML (e.g. reward weights), overridden by the command line's
    cfg.env_kwargs = dict(hp.pop("env_kwargs", None) or {}) | cfg.env_kwargs
    hp.pop("n_timesteps", None)
    hp.pop("n_envs", None)

    venv = _make_env(cfg, cfg.n_envs, cfg.seed)
    eval_env = _make_env(cfg, 8, cfg.seed + 1_000_000)
    resume_from = latest_checkpoint(out) if cfg.resume else None
    if cfg.resume and resume_from is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'}")
    if normalize:
        if resume_from is not None and resume_from[1] is not None:
            venv = VecNormalize.load(str(resume_from[1]), venv)
        else:
            venv = VecNormalize(venv, **({"gamma": hp.get("gamma", 0.99)} | norm_kwargs))
        eval_env = VecNormalize(eval_env, **(norm_kwargs | {"training": False, "norm_reward": False}))

    if resume_from is not None:
        model = Algo.load(str(resume_from[0]), env=venv, device="cpu")
    else:
        kwargs = {k: v for k, v in hp.items() if k != "policy_kwargs"}
        kwargs["learning_rate"] = learning_rate(hp.get("learning_rate", 3e-4))
        if action_noise is not None:
            sigma = float(action_noise.get("sigma", 0.1))
            n_act = venv.action_space.shape[0]
            kwargs["action_noise"] = NormalActionNoise(np.zeros(n_act), sigma * np.ones(n_act))
        model = Algo(
            policy,
            venv,
            seed=cfg.seed,
            device="cpu",
            tensorboard_log=None,
            policy_kwargs=_policy_kwargs(hp.get("policy_kwargs")),
            **kwargs,
        )
    if resume_from is not None and (out / "progress.csv").exists():
        k = len(list(out.glob("progress.*.csv")))
        (out / "progress.csv").rename(out / f"progress.{k}.csv")  # SB3's CSV logger would overwrite it
    model.set_logger(configure(str(out), ["csv", "tensorboard", "stdout"] if model.verbose else ["csv", "tensorboard"]))

    class Checkpoint(BaseCallback):
        """Atomic model + normalisation snapshots every ``checkpoint_freq`` steps (for --resume)."""

        def __init__(self) -> None:
            super().__init__()
            self.next_at = (model.num_timesteps // checkpoint_freq + 1) * checkpoint_freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                self.next_at += checkpoint_freq
                save_run(model, out / "checkpoints", tag=f"{self.num_timesteps}_steps")
            return True

    evaluator = EvalCallback(
        eval_env,
        n_eval_episodes=8,
        eval_freq=max(1, eval_freq // cfg.n_envs),
        log_path=str(out),
        best_model_save_path=None,
        deterministic=True,
        verbose=0,
    )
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
        "hyperparams": hp,
    }
    (out / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    with (out / "command.txt").open("a") as fh:
        fh.write(" ".join(shlex.quote(a) for a in sys.argv) + "\n")
    remaining = max(0, cfg.timesteps - model.num_timesteps)
    model.learn(
        total_timesteps=remaining,
        callback=CallbackList([Checkpoint(), evaluator]),
        reset_num_timesteps=resume_from is None,
        progress_bar=cfg.progress_bar,
    )
    save_run(model, out)
    plot_learning_curve(out)
    venv.close()
    eval_env.close()
    if cfg.eval_episodes > 0:
        write_evaluation(out, cfg.eval_episodes)
    return out


def write_evaluation(run_dir: str | Path, episodes: int = 20) -> dict[str, Any]:
    """Score a run's agent with the harness on seeds 10000.. and write ``evaluation.json`` (returned).

    The env gets the run's ``env_kwargs`` (e.g. its disturbances), as in training.
    """
    from rwvtol_gym.evaluation import aggregate, evaluate, metrics_to_dicts

    run_dir = Path(run_dir)
    agent = load_agent(run_dir)
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    seeds = list(range(10_000, 10_000 + episodes))
    metrics = evaluate(agent, config["env_id"], seeds, env_kwargs=config.get("env_kwargs") or {})
    record = {"env_id": config["env_id"], "seeds": seeds, "deterministic": True}
    record |= {"timesteps": int(agent.model.num_timesteps), "env_kwargs": config.get("env_kwargs") or {}}
    record |= {"aggregate": aggregate(metrics), "episodes": metrics_to_dicts(metrics)}
    (run_dir / "evaluation.json").write_text(json.dumps(record, indent=2))
    return record


def save_run(model: Any, directory: Path, tag: str | None = None) -> None:
    """Save the model and (if any) its VecNormalize statistics atomically into ``directory``."""
    from stable_baselines3.common.vec_env import VecNormalize

    name = "model.zip" if tag is None else f"model_{tag}.zip"
    _atomic_save(model.save, directory / name)
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        norm = "vecnormalize.pkl" if tag is None else f"vecnormalize_{tag}.pkl"
        _atomic_save(venv.save, directory / norm)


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
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


class AgentPolicy:
    """A trained SB3 agent as a :class:`~rwvtol_gym.evaluation.Predictor`, normalising observations itself.

    Args:
        model: The SB3 model.
        obs_rms: VecNormalize's observation statistics (``None``: no normalisation).
        clip_obs: VecNormalize's observation clip.
        epsilon: VecNormalize's epsilon.
    """

    def __init__(self, model: Any, obs_rms: Any = None, clip_obs: float = 10.0, epsilon: float = 1e-8) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Observations as the agent saw them in training."""
        if self.obs_rms is None:
            return obs
        z = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on raw env observations."""
        return self.model.predict(
            self.normalize(np.asarray(observation)),
            state=state,
            episode_start=episode_start,
            deterministic=deterministic,
        )


def load_agent(run_dir: str | Path) -> AgentPolicy:
    """Load a trained agent from a run directory (``model.zip`` and, if present, ``vecnormalize.pkl``).

    Raises:
        FileNotFoundError: If ``model.zip`` (or ``config.yml``) is missing, naming the file.
        ValueError: If a file is corrupt, naming the file.
    """
    import pickle
    import zipfile

    run_dir = Path(run_dir)
    model_path, config_path = run_dir / "model.zip", run_dir / "config.yml"
    for p in (model_path, config_path):
        if not p.is_file():
            raise FileNotFoundError(f"agent file not found: {p}")
    config = yaml.safe_load(config_path.read_text())
    Algo = _algo_class(config["algo"])
    try:
        model = Algo.load(str(model_path), device="cpu")
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError, RuntimeError) as exc:
        raise ValueError(f"corrupt agent model file {model_path}: {exc}") from exc
    norm_path = run_dir / "vecnormalize.pkl"
    if not config.get("normalize", True):
        return AgentPolicy(model)
    if not norm_path.is_file():
        raise FileNotFoundError(f"agent file not found: {norm_path} (the run used VecNormalize)")
    try:
        with norm_path.open("rb") as fh:
            norm = pickle.load(fh)
    except (pickle.UnpicklingError, EOFError, AttributeError, ValueError) as exc:
        raise ValueError(f"corrupt normalisation file {norm_path}: {exc}") from exc
    return AgentPolicy(model, norm.obs_rms, norm.clip_obs, norm.epsilon)

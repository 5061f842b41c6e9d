"""Grids of training runs (envs × algorithms × seeds) on Ray, on one machine or a cluster.

A grid file lists the runs; every run is one :func:`rwvtol_gym.training.train` call writing the usual run
directory (model, normalisation, config, progress, harness evaluation) to
``<out>/<algorithm>/<env id>/seed-<k>/``::

    python -m rwvtol_gym.experiments agents/grid.yml                 # local Ray, one CPU per run
    python -m rwvtol_gym.experiments agents/grid.yml --address auto  # the cluster of `ray start`
    python -m rwvtol_gym.experiments GRID.yml --tune                 # Ray Tune over the grid's `tune:` space

Without Ray installed (``pip install -e .[ray]``) the runs go one after another in this process.

The grid is idempotent: a finished run (its ``evaluation.json`` exists and its ``config.yml`` matches the grid
entry) is skipped, an interrupted one resumes from its latest checkpoint, a finished one without its
evaluation is only evaluated, and a directory whose config differs from the grid entry is refused unless
``--overwrite``. A failing run is reported with its error and does not stop the others. The summary (run,
status, wall time, success) is printed and written to ``<out>/<grid name>-summary.md`` and ``.json``.

Grid file (safe YAML; relative paths are relative to the grid file)::

    out: runs                       # root of the run directories (default: runs/ next to the file)
    seeds: [0, 1, 2]                # or a count: 3 -> 0, 1, 2; default for every block
    eval_episodes: 20               # harness episodes after training (seeds 10000..)
    algorithms:                     # optional: names other than ppo/sac/td3, or other hyperparameter files
      ppo-dr: {algo: ppo, hyperparams: hyperparams/ppo-dr.yml}
    grid:                           # each block is a product envs × algorithms × seeds
      - envs: [rwvtol/Hexacopter-Hover-v1, rwvtol/TiltQuad-Hover-v0]
        algorithms: [ppo, sac]
        timesteps: 200000           # optional: the budget (default: n_timesteps of the hyperparameters)
        n_envs: 16                  # optional: vehicles per batched env (default: n_envs of the hyperparameters)
        env_kwargs: {params: report}          # optional: env keyword arguments
        hyperparams: {learning_rate: 0.001}   # optional: on top of the hyperparameter file's entry
    tune:                           # for --tune: Ray Tune with the Optuna searcher and ASHA early stopping
      algorithm: ppo                # with env, seed, timesteps, n_envs, env_kwargs, hyperparams as in a block
      env: rwvtol/Hexacopter-Hover-v1
      timesteps: 200000             # a trial's budget
      evaluations: 4                # harness evaluations per trial: ASHA's rungs (reduction_factor: 3)
      eval_episodes: 10
      num_samples: 20               # trials
      metric: success_rate          # or failure_rate, rms_position_error, ... (mode: max or min)
      output: hyperparams/ppo-tuned.yml   # the best config (default: <out>/tune/<algorithm>.yml)
      space:                        # uniform, loguniform, int (bounds included) or choice
        learning_rate: {loguniform: [1.0e-5, 1.0e-3]}
        policy_kwargs.net_arch: {choice: [[64, 64], [128, 128]]}

``seeds``, ``timesteps``, ``n_envs``, ``env_kwargs``, ``hyperparams`` and ``eval_episodes`` at the top level
are defaults for every block (a block's ``env_kwargs`` and ``hyperparams`` add to the top level's). Built-in
algorithm names (``ppo``, ``sac``, ``td3``) read ``agents/hyperparams/<algo>.yml`` of this repository unless
``algorithms:`` says otherwise.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import csv
import fnmatch
import inspect
import io
import json
import math
import os
import secrets
import shutil
import signal
import socket
import sys
import tarfile
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

import rwvtol_gym
from rwvtol_gym.training import (
    ACTIVATIONS,
    ALGO_KWARGS,
    ALGOS,
    DEFAULT_EVAL_FREQ,
    RUN_KEYS,
    SELECTION_DIR,
    Selection,
    TrainConfig,
    algo_class,
    latest_checkpoint,
    learning_rate,
    load_hyperparams,
    model_timesteps,
    train,
    trained_timesteps,
    write_evaluation,
)

HYPERPARAMS_DIR = Path(__file__).resolve().parent.parent / "agents" / "hyperparams"
TOP_KEYS = {"out", "seeds", "timesteps", "n_envs", "env_kwargs", "hyperparams", "eval_episodes", "algorithms"}
TOP_KEYS |= {"grid", "tune"}
BLOCK_KEYS = {"envs", "algorithms", "seeds", "timesteps", "n_envs", "env_kwargs", "hyperparams", "eval_episodes"}
ALGORITHM_KEYS = {"algo", "hyperparams"}
TUNE_KEYS = {
    "algorithm",  # a name of the grid's algorithms (or ppo/sac/td3)
    "env",  # the env id
    "seed",  # training seed of every trial, and the searcher's seed (default 0)
    "timesteps",  # budget of a trial that is not stopped early
    "n_envs",
    "env_kwargs",
    "hyperparams",  # fixed overrides on top of the hyperparameter file
    "space",  # hyperparameter -> {uniform|loguniform: [lo, hi]} | {int: [lo, hi]} | {choice: [...]}
    "num_samples",  # trials (default 20)
    "metric",  # a harness metric (METRICS; default success_rate)
    "mode",  # max or min (default: the metric's natural direction)
    "eval_episodes",  # harness episodes per evaluation of a trial (default 10)
    "evaluations",  # evaluations per trial, the ASHA rungs (default 4)
    "reduction_factor",  # ASHA's: keep the best 1/factor at each rung (default 3)
    "output",  # the best config, in the agents/hyperparams format (default <out>/tune/<algorithm>.yml)
}
# Harness metrics a trial can be ranked by, with the direction that is better.
METRICS = {
    "success_rate": "max",
    "strict_success_rate": "max",
    "failure_rate": "min",
    "episode_return": "max",
    "rms_position_error": "min",
    "final_position_error": "min",
    "rms_attitude_error": "min",
    "final_attitude_error": "min",
}
DISTRIBUTIONS = ("uniform", "loguniform", "int", "choice")
# Fields of config.yml that the grid entry determines (train() writes them); others are not compared.
CONFIG_FIELDS = ("algo", "env_id", "env_kwargs", "seed", "n_envs", "timesteps", "normalize", "action_noise")
CONFIG_FIELDS += ("policy", "hyperparams", "curriculum", "select_best", "train_episode_steps")
TOKEN_NAME = ".grid-token"
POLL_S = 1.0


class GridError(ValueError):
    """Bad grid input, found before anything starts; the message names the offending entry."""


# ----------------------------------------------------------------------------------------------- grid file


@dataclass
class RunSpec:
    """One training run of a grid.

    Attributes:
        name: The algorithm's name in the grid (the first part of the run directory, e.g. ``ppo-dr``).
        algo: The SB3 algorithm (``ppo``, ``sac`` or ``td3``).
        env_id: The registered env id.
        seed: Training seed.
        timesteps: Total environment steps.
        n_envs: Vehicles in the batched training env.
        hyperparams: Resolved hyperparameters (file entry plus the grid's overrides).
        env_kwargs: Env keyword arguments from the grid (on top of the hyperparameters' ``env_kwargs``).
        eval_episodes: Harness episodes after training.
        hyperparams_file: The hyperparameter file, for the record.
    """

    name: str
    algo: str
    env_id: str
    seed: int
    timesteps: int
    n_envs: int
    hyperparams: dict[str, Any]
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_episodes: int = 20
    hyperparams_file: str = ""

    @property
    def run_id(self) -> str:
        """``<algorithm>/<env id>/seed-<k>``, also the run directory relative to the grid's root."""
        return f"{self.name}/{self.env_id}/seed-{self.seed}"

    def directory(self, root: Path) -> Path:
        """The run directory under ``root``."""
        return root / self.name / self.env_id / f"seed-{self.seed}"

    def train_config(self, out: Path, resume: bool, threads: int) -> TrainConfig:
        """The :class:`TrainConfig` of this run, written to ``out``."""
        return TrainConfig(
            algo=self.algo,
            env_id=self.env_id,
            hyperparams=copy.deepcopy(self.hyperparams),
            timesteps=self.timesteps,
            seed=self.seed,
            n_envs=self.n_envs,
            out=out,
            resume=resume,
            eval_episodes=self.eval_episodes,
            progress_bar=False,
            env_kwargs=copy.deepcopy(self.env_kwargs),
            threads=threads,
        )

    def expected_config(self) -> dict[str, Any]:
        """The fields of the ``config.yml`` that :func:`train` writes for this run, as YAML reads them back."""
        hp = self.hyperparams
        config = {
            "algo": self.algo,
            "env_id": self.env_id,
            # train() merges the hyperparameters' env_kwargs under its own
            "env_kwargs": dict(hp.get("env_kwargs") or {}) | self.env_kwargs,
            "seed": self.seed,
            "n_envs": self.n_envs,
            "timesteps": self.timesteps,
            "normalize": hp.get("normalize", True),
            "action_noise": hp.get("action_noise"),
            "policy": hp.get("policy", "MlpPolicy"),
            "hyperparams": {k: v for k, v in hp.items() if k not in RUN_KEYS},
            "curriculum": hp.get("curriculum"),
            "train_episode_steps": hp.get("train_episode_steps"),
            # train() stores the parsed entry (``true`` becomes its default episode count) and the interval
            "select_best": sel.record(hp.get("eval_freq", DEFAULT_EVAL_FREQ))
            if (sel := Selection.from_hyperparams(hp.get("select_best")))
            else None,
        }
        return yaml.safe_load(yaml.safe_dump(config))


@dataclass
class TuneSpec:
    """The ``tune:`` section of a grid (see ``TUNE_KEYS``)."""

    run: RunSpec
    space: dict[str, dict[str, list[Any]]]
    num_samples: int
    metric: str
    mode: str
    evaluations: int
    reduction_factor: int
    output: Path


@dataclass
class Grid:
    """A parsed grid file."""

    path: Path
    out: Path
    runs: list[RunSpec]
    tune: TuneSpec | None


def _check_keys(entry: Any, allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(entry, dict):
        raise GridError(f"{where}: expected a mapping, got {type(entry).__name__}")
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise GridError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    return entry


def _positive_int(value: Any, where: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise GridError(f"{where}: expected an integer >= {minimum}, got {value!r}")
    return value


def _seeds(value: Any, where: str) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        return list(range(_positive_int(value, where)))
    if not isinstance(value, list) or not value:
        raise GridError(f"{where}: expected a list of seeds or a count, got {value!r}")
    seeds = [_positive_int(s, where, minimum=0) for s in value]
    if len(set(seeds)) != len(seeds):
        raise GridError(f"{where}: repeated seed in {seeds}")
    return seeds


def _env_id(value: Any, where: str) -> str:
    if not isinstance(value, str) or value not in gym.registry:
        raise GridError(f"{where}: unknown env id {value!r}; registered rwvtol ids: {list(rwvtol_gym.ENV_IDS)}")
    return value


def _check_hyperparams(hp: dict[str, Any], algo: str, where: str) -> None:
    """The checks train() would make late, made before anything starts."""
    allowed = ALGO_KWARGS[algo] | RUN_KEYS
    unknown = sorted(set(hp) - allowed)
    if unknown:
        raise GridError(f"{where}: unknown hyperparameter(s) {unknown} for {algo}; allowed: {sorted(allowed)}")
    try:
        learning_rate(hp.get("learning_rate", 3e-4))
    except ValueError as exc:
        raise GridError(f"{where}: {exc}") from None
    activation = (hp.get("policy_kwargs") or {}).get("activation_fn")
    if activation is not None and activation not in ACTIVATIONS:
        raise GridError(
            f"{where}: policy_kwargs.activation_fn must be one of {sorted(ACTIVATIONS)}, got {activation!r}"
        )


def _algorithms(raw: Any, base: Path) -> dict[str, tuple[str, Path]]:
    """Algorithm names -> (SB3 algorithm, hyperparameter file): the built-ins and the grid's ``algorithms:``."""
    table = {name: (name, HYPERPARAMS_DIR / f"{name}.yml") for name in ALGOS}
    for name, entry in _check_keys(raw or {}, set(raw or {}), "algorithms").items():
        entry = _check_keys(entry, ALGORITHM_KEYS, f"algorithms.{name}")
        algo = entry.get("algo", name)
        if algo not in ALGOS:
            raise GridError(f"algorithms.{name}: unknown algo {algo!r}; set algo: to one of {list(ALGOS)}")
        hp_file = entry.get("hyperparams")
        table[name] = (algo, (base / hp_file) if hp_file else HYPERPARAMS_DIR / f"{algo}.yml")
    return table


def _resolve(
    name: str,
    env_id: str,
    seed: int,
    settings: dict[str, Any],
    algorithms: dict[str, tuple[str, Path]],
    where: str,
) -> RunSpec:
    """One run: the hyperparameter file's entry for the env, the grid's overrides, the budgets."""
    if name not in algorithms:
        raise GridError(
            f"{where}: unknown algorithm {name!r}; choose one of {sorted(algorithms)} or define it under algorithms:"
        )
    algo, hp_file = algorithms[name]
    try:
        hp = load_hyperparams(hp_file, env_id, algo)
    except (FileNotFoundError, ValueError) as exc:
        raise GridError(f"{where}: {exc}") from None
    overrides = settings.get("hyperparams") or {}
    if not isinstance(overrides, dict):
        raise GridError(f"{where}: hyperparams must be a mapping of overrides, got {overrides!r}")
    hp = hp | copy.deepcopy(overrides)
    _check_hyperparams(hp, algo, where)
    env_kwargs = settings.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise GridError(f"{where}: env_kwargs must be a mapping, got {env_kwargs!r}")
    timesteps = settings.get("timesteps", hp.get("n_timesteps", 100_000))
    n_envs = settings.get("n_envs", hp.get("n_envs", 16))
    return RunSpec(
        name=name,
        algo=algo,
        env_id=env_id,
        seed=seed,
        timesteps=_positive_int(timesteps, f"{where}: timesteps"),
        n_envs=_positive_int(n_envs, f"{where}: n_envs"),
        hyperparams=hp,
        env_kwargs=copy.deepcopy(env_kwargs),
        eval_episodes=_positive_int(settings.get("eval_episodes", 20), f"{where}: eval_episodes", minimum=0),
        hyperparams_file=str(hp_file),
    )


def load_grid(path: str | Path, out: str | Path | None = None) -> Grid:
    """Parse and check a grid file; every run is resolved (hyperparameters loaded) before anything starts.

    Args:
        path: The grid YAML.
        out: Root of the run directories, overriding the file's ``out:``.

    Raises:
        GridError: For an unknown key, env id or algorithm, a bad value or a missing file, naming it.
    """
    path = Path(path)
    if not path.is_file():
        raise GridError(f"grid file not found: {path}")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise GridError(f"{path}: not valid YAML: {exc}") from None
    raw = _check_keys(raw, TOP_KEYS, str(path))
    base = path.resolve().parent
    root = Path(out) if out is not None else base / raw.get("out", "runs")
    algorithms = _algorithms(raw.get("algorithms"), base)
    defaults = {
        k: raw[k] for k in ("seeds", "timesteps", "n_envs", "env_kwargs", "hyperparams", "eval_episodes") if k in raw
    }
    blocks = raw.get("grid") or []
    if not isinstance(blocks, list) or (not blocks and "tune" not in raw):
        raise GridError(f"{path}: grid: must be a non-empty list of blocks (envs, algorithms, seeds, ...)")
    runs: list[RunSpec] = []
    seen: set[str] = set()
    for i, block in enumerate(blocks):
        where = f"grid[{i}]"
        block = _check_keys(block, BLOCK_KEYS, where)
        settings = defaults | block
        for key in ("hyperparams", "env_kwargs"):  # a block adds to the top level's mappings
            if isinstance(defaults.get(key), dict) and isinstance(block.get(key), dict):
                settings[key] = defaults[key] | block[key]
        for key in ("envs", "algorithms"):
            if not isinstance(settings.get(key), list) or not settings[key]:
                raise GridError(f"{where}: {key} must be a non-empty list")
        envs = [_env_id(e, f"{where}.envs") for e in settings["envs"]]
        seeds = _seeds(settings.get("seeds", [0]), f"{where}.seeds")
        for name in settings["algorithms"]:
            for env_id in envs:
                spec0 = _resolve(name, env_id, seeds[0], settings, algorithms, f"{where} ({name}, {env_id})")
                for seed in seeds:
                    spec = copy.deepcopy(spec0)
                    spec.seed = seed
                    if spec.run_id in seen:
                        raise GridError(f"{where}: run {spec.run_id} is listed twice")
                    seen.add(spec.run_id)
                    runs.append(spec)
    tune = _load_tune(raw["tune"], algorithms, base, root) if "tune" in raw else None
    return Grid(path=path, out=root.resolve(), runs=runs, tune=tune)


def _load_tune(raw: Any, algorithms: dict[str, tuple[str, Path]], base: Path, root: Path) -> TuneSpec:
    raw = _check_keys(raw, TUNE_KEYS, "tune")
    for key in ("algorithm", "env", "space"):
        if key not in raw:
            raise GridError(f"tune: missing {key}:")
    env_id = _env_id(raw["env"], "tune.env")
    settings = {k: raw[k] for k in ("timesteps", "n_envs", "env_kwargs", "hyperparams") if k in raw}
    settings["eval_episodes"] = raw.get("eval_episodes", 10)
    seed = _positive_int(raw.get("seed", 0), "tune.seed", minimum=0)
    run = _resolve(raw["algorithm"], env_id, seed, settings, algorithms, "tune")
    if run.eval_episodes < 1:
        raise GridError("tune.eval_episodes: the metric needs at least one episode")
    space = _check_keys(raw["space"], set(raw["space"] or {}), "tune.space")
    if not space:
        raise GridError("tune.space: empty search space")
    allowed = ALGO_KWARGS[run.algo] | RUN_KEYS
    for name, dist in space.items():
        where = f"tune.space.{name}"
        if name.split(".")[0] not in allowed - {"n_timesteps", "eval_freq", "checkpoint_freq"}:
            raise GridError(f"{where}: unknown hyperparameter for {run.algo}; allowed: {sorted(allowed)}")
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
            raise GridError(f"{where}: expected one of {{{', '.join(DISTRIBUTIONS)}: [...]}}, got {dist!r}")
        kind, args = next(iter(dist.items()))
        if not isinstance(args, list) or not args:
            raise GridError(f"{where}: {kind} needs a list, got {args!r}")
        if kind != "choice":
            numeric = all(isinstance(a, int | float) and not isinstance(a, bool) for a in args)
            if len(args) != 2 or not numeric or not args[0] < args[1]:
                raise GridError(f"{where}: {kind} needs [low, high] with low < high, got {args!r}")
            if kind == "loguniform" and args[0] <= 0:
                raise GridError(f"{where}: loguniform needs low > 0, got {args!r}")
            if kind == "int" and not all(isinstance(a, int) for a in args):
                raise GridError(f"{where}: int needs integer bounds, got {args!r}")
    metric = raw.get("metric", "success_rate")
    if metric not in METRICS:
        raise GridError(f"tune.metric: unknown metric {metric!r}; choose one of {sorted(METRICS)}")
    mode = raw.get("mode", METRICS[metric])
    if mode not in ("max", "min"):
        raise GridError(f"tune.mode: expected max or min, got {mode!r}")
    evaluations = _positive_int(raw.get("evaluations", 4), "tune.evaluations")
    if run.timesteps // evaluations < 1:
        raise GridError(f"tune: {evaluations} evaluations do not fit in {run.timesteps} steps")
    output = base / raw["output"] if "output" in raw else root / "tune" / f"{raw['algorithm']}.yml"
    return TuneSpec(
        run=run,
        space=space,
        num_samples=_positive_int(raw.get("num_samples", 20), "tune.num_samples"),
        metric=metric,
        mode=mode,
        evaluations=evaluations,
        reduction_factor=_positive_int(raw.get("reduction_factor", 3), "tune.reduction_factor", minimum=2),
        output=output,
    )


# ----------------------------------------------------------------------------------------------- run state


def _sb3_default(algo: str, name: str) -> Any:
    """The SB3 constructor's default of a hyperparameter (``inspect.Parameter.empty`` where it has none)."""
    parameter = inspect.signature(algo_class(algo).__init__).parameters.get(name)
    return inspect.Parameter.empty if parameter is None else parameter.default


def config_differences(spec: RunSpec, run_dir: Path) -> list[str]:
    """How the ``config.yml`` in ``run_dir`` differs from the grid entry (empty: it matches).

    A hyperparameter that one side leaves out counts as SB3's default: a run trained before a file spelled
    out ``ent_coef: 0.0`` trained with the same value.
    """
    try:
        config = yaml.safe_load((run_dir / "config.yml").read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        return [f"config.yml unreadable ({exc})"]
    if not isinstance(config, dict):
        return ["config.yml is not a mapping"]
    expected = spec.expected_config()
    diffs = []
    for key in CONFIG_FIELDS:
        ours, theirs = config.get(key), expected[key]
        if key == "hyperparams" and isinstance(ours, dict):
            for name in sorted(set(ours) | set(theirs)):
                a = ours[name] if name in ours else _sb3_default(spec.algo, name)
                b = theirs[name] if name in theirs else _sb3_default(spec.algo, name)
                if a != b:
                    shown = ["(not set)" if v is inspect.Parameter.empty else repr(v) for v in (a, b)]
                    diffs.append(f"hyperparams.{name}: {shown[0]} in config.yml, {shown[1]} in the grid")
        elif ours != theirs:
            diffs.append(f"{key}: {ours!r} in config.yml, {theirs!r} in the grid")
    return diffs


def _written_before_config(name: str) -> bool:
    """Whether a file is one that a run writes before its ``config.yml`` (its log, SB3's log files, temporaries)."""
    return name in ("train.log", "progress.csv") or name.startswith(("events.out.tfevents.", "."))


def inspect_run(spec: RunSpec, run_dir: Path) -> tuple[str, str]:
    """What a run directory needs: ``(state, detail)``.

    States: ``done`` (skip), ``evaluate`` (trained, evaluation missing or of another episode count),
    ``resume`` (interrupted after a checkpoint), ``new`` (nothing there, or interrupted before any checkpoint)
    and ``mismatch`` (not this grid entry's run: refused unless overwritten).
    """
    if not run_dir.is_dir() or not any(run_dir.iterdir()):
        return "new", ""
    if not (run_dir / "config.yml").is_file():
        if all(_written_before_config(p.name) for p in run_dir.iterdir()):
            return "new", "interrupted before it wrote its config: starts again"
        return "mismatch", "no config.yml: not a run directory"
    diff = config_differences(spec, run_dir)
    if diff:
        return "mismatch", "; ".join(diff)
    steps = model_timesteps(run_dir / "model.zip") if (run_dir / "model.zip").is_file() else None
    # a run that ships its best snapshot (select_best) has a model.zip of fewer steps than it trained
    trained = steps is not None and (trained_timesteps(run_dir) or 0) >= spec.timesteps
    if trained:
        try:
            record = json.loads((run_dir / "evaluation.json").read_text())
            if len(record.get("seeds", [])) == spec.eval_episodes and record.get("timesteps") == steps:
                return "done", ""
        except (OSError, ValueError):
            pass
        return ("evaluate", "") if spec.eval_episodes > 0 else ("done", "")
    if latest_checkpoint(run_dir) is not None:
        return "resume", ""
    return "new", "interrupted before its first checkpoint: starts again"


# ----------------------------------------------------------------------------------------------- one run


@dataclass
class RunJob:
    """What a worker needs to execute one run (picklable, sent to Ray workers).

    Attributes:
        spec: The run.
        run_dir: Its directory as the driver sees it (absolute).
        action: ``new``, ``resume`` or ``evaluate`` (see :func:`inspect_run`).
        token: The random content of ``<out>/.grid-token``: a worker that reads it sees the driver's files.
        token_path: Where the token is.
        copy_results: Work in a temporary directory and send the run back, even on a shared filesystem.
        cpus: CPUs of the run (torch and numba threads).
        command: The command line recorded in the run's ``command.txt``.
        archive: The driver's partial run directory (resume/evaluate on a node without the shared files).
    """

    spec: RunSpec
    run_dir: str
    action: str
    token: str
    token_path: str
    copy_results: bool = False
    cpus: int = 1
    command: list[str] = field(default_factory=list)
    archive: bytes | None = None


@dataclass
class RunResult:
    """The outcome of one run, one row of the summary."""

    run: str
    status: str  # finished, resumed, evaluated, skipped, failed, interrupted
    wall_s: float | None = None
    success_rate: float | None = None
    episodes: int | None = None
    timesteps: int | None = None
    error: str | None = None
    node: str | None = None
    archive: bytes | None = None


def _pack(directory: Path) -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        tar.add(directory, arcname=".")
    return buf.getvalue()


def _unpack(data: bytes, directory: Path) -> None:
    """Replace ``directory`` by an archive from :func:`_pack`."""
    if directory.exists():
        shutil.rmtree(directory)
    directory.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        tar.extractall(directory, filter="data")


def read_progress(run_dir: Path) -> int | None:
    """The latest ``time/total_timesteps`` of a run's ``progress.csv`` (SB3 logs one row per rollout)."""
    try:
        with (run_dir / "progress.csv").open() as fh:
            rows = list(csv.DictReader(fh))
    except OSError:
        return None
    for row in reversed(rows):
        value = row.get("time/total_timesteps")
        if value:
            return int(float(value))
    return None


def _set_threads(cpus: int) -> None:
    """Keep a run on its CPUs: torch is set by TrainConfig.threads, the parallel numba kernels here."""
    try:
        import numba

        numba.set_num_threads(max(1, min(cpus, numba.config.NUMBA_NUM_THREADS)))
    except (ImportError, ValueError):
        pass


def execute_run(job: RunJob, report: Callable[[str, int | None, str], None] | None = None) -> RunResult:
    """Train, resume or evaluate one run; never raises (a failure is the result's ``error``).

    Args:
        job: The run and what it needs.
        report: Called with ``(run, steps, phase)`` about once a second while it runs (the live progress).
    """
    spec = job.spec
    t0 = time.perf_counter()
    node = socket.gethostname()
    try:
        shared = Path(job.token_path).read_text() == job.token and not job.copy_results
    except OSError:
        shared = False
    scratch = None if shared else Path(tempfile.mkdtemp(prefix="rwvtol-run-"))
    run_dir = Path(job.run_dir) if scratch is None else scratch / "run"
    if scratch is not None and job.archive is not None:
        _unpack(job.archive, run_dir)
    if job.action == "new" and run_dir.exists():
        shutil.rmtree(run_dir)  # interrupted before its first checkpoint, or overwritten: start clean
    run_dir.mkdir(parents=True, exist_ok=True)

    stop = threading.Event()

    def watch() -> None:
        while not stop.wait(POLL_S):
            phase = "evaluating" if job.action == "evaluate" or (run_dir / "model.zip").exists() else "training"
            report(spec.run_id, read_progress(run_dir), phase)  # type: ignore[misc]

    watcher = threading.Thread(target=watch, daemon=True) if report is not None else None
    if watcher is not None:
        watcher.start()
    status, error, record = {"new": "finished", "resume": "resumed", "evaluate": "evaluated"}[job.action], None, None
    argv = sys.argv
    try:
        # train() records sys.argv in command.txt: in a Ray worker that would be the worker's own command line
        sys.argv = list(job.command)
        _set_threads(job.cpus)
        with (run_dir / "train.log").open("a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            try:
                if job.action != "evaluate":
                    train(spec.train_config(run_dir, resume=job.action == "resume", threads=job.cpus))
                elif spec.eval_episodes > 0:
                    write_evaluation(run_dir, spec.eval_episodes)
                if spec.eval_episodes > 0:
                    record = json.loads((run_dir / "evaluation.json").read_text())
            except Exception as exc:  # a failing run is reported, the grid goes on
                traceback.print_exc(file=log)
                status, error = "failed", f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # e.g. the run directory cannot be written
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    finally:
        sys.argv = argv
        stop.set()
        if watcher is not None:
            watcher.join()
    result = RunResult(run=spec.run_id, status=status, wall_s=time.perf_counter() - t0, error=error, node=node)
    if record is not None:
        result.success_rate = record["aggregate"]["success_rate"]
        result.episodes = len(record["seeds"])
        result.timesteps = trained_timesteps(run_dir)  # a selected snapshot's record has its own, earlier step
    if scratch is not None:
        result.archive = _pack(run_dir)
        shutil.rmtree(scratch, ignore_errors=True)
    return result


def _rewrite_card(run_dir: Path) -> None:
    """Regenerate the model card of a run sent back from a scratch directory (it names the run's path)."""
    from rwvtol_gym.hub import CARD, model_card, read_run

    if (run_dir / "evaluation.json").is_file():
        (run_dir / CARD).write_text(model_card(read_run(run_dir)))


def prune_run(run_dir: Path) -> None:
    """Remove what a finished run needs no more: its resume checkpoints and tensorboard logs (not shipped).

    The run still counts as finished (:func:`inspect_run` reads ``model.zip`` and ``evaluation.json``).
    """
    shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    shutil.rmtree(run_dir / SELECTION_DIR, ignore_errors=True)  # model.zip is a copy of its snapshot
    for events in run_dir.glob("events.out.tfevents.*"):
        events.unlink()


def _result_of_finished(spec: RunSpec, run_dir: Path) -> RunResult:
    result = RunResult(run=spec.run_id, status="skipped")
    try:
        record = json.loads((run_dir / "evaluation.json").read_text())
        result.success_rate = record["aggregate"]["success_rate"]
        result.episodes = len(record["seeds"])
    except (OSError, ValueError, KeyError):
        pass
    result.timesteps = trained_timesteps(run_dir)
    return result


# ----------------------------------------------------------------------------------------------- engines


class ProgressBoard:
    """The latest ``(steps, phase)`` of every running run; a Ray actor on a cluster, a dict here."""

    def __init__(self) -> None:
        self.state: dict[str, tuple[int | None, str]] = {}

    def update(self, run: str, steps: int | None, phase: str) -> None:
        """Record a run's progress."""
        self.state[run] = (steps, phase)

    def snapshot(self) -> dict[str, tuple[int | None, str]]:
        """Everything recorded so far."""
        return dict(self.state)


class ProgressView:
    """One live line per run (rich, when printing to a terminal), else a line per start and end."""

    def __init__(self, specs: Sequence[RunSpec], enabled: bool = True) -> None:
        self.specs = {s.run_id: s for s in specs}
        self.started: set[str] = set()
        self.finished: set[str] = set()
        self.progress = None
        self.tasks: dict[str, Any] = {}
        if enabled and sys.stdout.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self.progress = Progress(
                TextColumn("{task.description:<44}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[phase]:<11}"),
                TimeElapsedColumn(),
                # bound to the terminal now: a sequential run redirects sys.stdout to its train.log
                console=Console(file=sys.stdout),
                redirect_stdout=False,
                redirect_stderr=False,
            )
            for run, spec in self.specs.items():
                self.tasks[run] = self.progress.add_task(run, total=spec.timesteps, phase="queued", start=False)
            self.progress.start()

    def update(self, run: str, steps: int | None, phase: str) -> None:
        """A run's latest progress (ignored once it has finished: the last report can arrive after its end)."""
        if run in self.finished:
            return
        if run not in self.started:
            self.started.add(run)
            if self.progress is None:
                print(f"  started  {run}", flush=True)
            else:
                self.progress.start_task(self.tasks[run])
        if self.progress is not None:
            self.progress.update(self.tasks[run], completed=steps or 0, phase=phase)

    def finish(self, result: RunResult) -> None:
        """A run's end."""
        self.finished.add(result.run)
        wall = f"{result.wall_s:.0f} s" if result.wall_s is not None else ""
        if self.progress is None:
            tail = f"  ({result.error})" if result.error else ""
            print(f"  {result.status:<9}{result.run}  {wall}{tail}", flush=True)
        else:
            task = self.tasks[result.run]
            done = self.specs[result.run].timesteps if result.status != "failed" else None
            self.progress.update(task, completed=done or self.progress.tasks[task].completed, phase=result.status)
            self.progress.stop_task(task)

    def close(self) -> None:
        """Leave the final lines on screen."""
        if self.progress is not None:
            self.progress.stop()


def run_sequential(jobs: Sequence[RunJob], view: ProgressView, on_result: Callable[[RunResult], None]) -> None:
    """Run the jobs one after another in this process."""
    for job in jobs:
        view.update(job.spec.run_id, None, "training")
        on_result(execute_run(job, view.update))


def _execute_remote(job: RunJob, board: Any) -> RunResult:
    """A Ray task: :func:`execute_run` reporting to the driver's progress board."""
    import ray

    result = execute_run(job, lambda run, steps, phase: board.update.remote(run, steps, phase))
    # several Ray nodes can share a host (and its name): the node id tells them apart
    result.node = f"{result.node} (Ray node {ray.get_runtime_context().get_node_id()[:8]})"
    return result


def run_on_ray(jobs: Sequence[RunJob], view: ProgressView, on_result: Callable[[RunResult], None], cpus: int) -> None:
    """Run the jobs as Ray tasks of ``cpus`` CPUs each (Ray must be initialised)."""
    import ray

    board = ray.remote(num_cpus=0)(ProgressBoard).remote()
    # max_retries=0: a run that dies is reported and can be resumed, not silently run twice
    remote = ray.remote(num_cpus=cpus, max_retries=0)(_execute_remote)
    pending = {remote.remote(job, board): job for job in jobs}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1, timeout=POLL_S)
        for run, (steps, phase) in ray.get(board.snapshot.remote()).items():
            view.update(run, steps, phase)
        for ref in done:
            job = pending.pop(ref)
            try:
                result = ray.get(ref)
            except Exception as exc:  # the worker died (killed, out of memory, node lost)
                result = RunResult(run=job.spec.run_id, status="failed", error=f"{type(exc).__name__}: {exc}")
            on_result(result)


def _address_reachable(address: str, timeout: float) -> None:
    """Fail fast on a refused or unresolvable ``host:port`` (Ray itself retries for a minute or more)."""
    target = address.split("://", 1)[-1]
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        return  # "auto" or a form Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ConnectionError(f"cannot reach a Ray cluster at {address}: {exc}") from None


def init_ray(address: str | None, num_cpus: int, timeout: float) -> str:
    """Start a local Ray instance with ``num_cpus`` CPUs, or connect to ``address``; returns a description.

    Raises:
        ConnectionError: If no cluster answers at ``address`` within ``timeout`` seconds, naming it.
    """
    import logging

    import ray

    if address is None:
        # "local": a new instance even where `ray start` runs on this machine (None would join that one)
        context = ray.init(address="local", num_cpus=num_cpus, logging_level=logging.WARNING, log_to_driver=False)
        where = f"local Ray instance ({num_cpus} CPUs)"
    else:
        _address_reachable(address, timeout)
        box: dict[str, Any] = {}

        def connect() -> None:
            try:
                box["context"] = ray.init(address=address, logging_level=logging.ERROR, log_to_driver=False)
            except Exception as exc:  # reported by the caller's thread
                box["error"] = exc

        # ray.init has no timeout of its own; a daemon thread lets the command give up on it
        thread = threading.Thread(target=connect, daemon=True)
        thread.start()
        thread.join(timeout)
        if thread.is_alive():
            raise ConnectionError(f"no Ray cluster answered at {address} within {timeout:g} s (see `ray status`)")
        if "error" in box:
            raise ConnectionError(f"cannot connect to a Ray cluster at {address}: {box['error']}") from None
        context = box["context"]
        cpus = ray.cluster_resources().get("CPU", 0)
        where = f"Ray cluster at {address} ({len(ray.nodes())} node(s), {cpus:g} CPUs)"
    url = getattr(context, "dashboard_url", None)
    return where + (f", dashboard http://{url}" if url else "")


# ----------------------------------------------------------------------------------------------- summary


def summary_markdown(results: Sequence[RunResult], title: str) -> str:
    """The summary table (run, status, wall time, success, steps, error) as markdown."""
    lines = [f"# {title}", "", "| run | status | wall time | success | steps | error |", "|---|---|---|---|---|---|"]
    for r in results:
        wall = f"{r.wall_s:.1f} s" if r.wall_s is not None else "–"
        success = f"{100 * r.success_rate:.0f} % of {r.episodes}" if r.success_rate is not None else "–"
        steps = f"{r.timesteps:,}" if r.timesteps is not None else "–"
        error = (r.error or "").replace("|", "\\|").replace("\n", " ")[:200]
        lines.append(f"| {r.run} | {r.status} | {wall} | {success} | {steps} | {error} |")
    counts = {s: sum(r.status == s for r in results) for s in dict.fromkeys(r.status for r in results)}
    lines += ["", ", ".join(f"{n} {s}" for s, n in counts.items())]
    return "\n".join(lines) + "\n"


def write_summary(grid: Grid, results: Sequence[RunResult], engine: str, wall_s: float) -> tuple[Path, Path]:
    """``<out>/<grid name>-summary.md`` and ``.json``; returns their paths."""
    grid.out.mkdir(parents=True, exist_ok=True)
    stem = grid.out / f"{grid.path.stem}-summary"
    title = f"Grid {grid.path.name}: {len(results)} runs, {engine}, {wall_s:.0f} s"
    md = stem.with_suffix(".md")
    md.write_text(summary_markdown(results, title))
    record = {
        "grid": str(grid.path),
        "out": str(grid.out),
        "engine": engine,
        "wall_s": wall_s,
        "runs": [{k: v for k, v in asdict(r).items() if k != "archive"} for r in results],
    }
    js = stem.with_suffix(".json")
    js.write_text(json.dumps(record, indent=2))
    return md, js


# ----------------------------------------------------------------------------------------------- tune


def _decode(space: dict[str, dict[str, list[Any]]], sample: dict[str, Any]) -> dict[str, Any]:
    """Sampled values by hyperparameter name (choices are sampled as indices: Optuna takes scalars only)."""
    values = {}
    for name, dist in space.items():
        kind, args = next(iter(dist.items()))
        values[name] = copy.deepcopy(args[sample[name]]) if kind == "choice" else sample[name]
    return values


def _apply(hp: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """``hp`` with dotted names (``policy_kwargs.net_arch``) set inside their mappings."""
    hp = copy.deepcopy(hp)
    for name, value in values.items():
        *parents, leaf = name.split(".")
        node = hp
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return hp


def _metric(record: dict[str, Any], metric: str) -> float:
    value = record["aggregate"][metric]
    return float(value["mean"] if isinstance(value, dict) else value)


def tune_trial(sample: dict[str, Any], tune_spec: TuneSpec, cpus: int) -> None:
    """One Ray Tune trial: trains, and reports the harness metric at every checkpoint and at the end.

    The training runs in a thread so that its checkpoints can be scored while it goes on; when ASHA stops the
    trial, Tune ends the trial's process and the thread with it.
    """
    from ray import tune

    spec = copy.deepcopy(tune_spec.run)
    spec.hyperparams = _apply(spec.hyperparams, _decode(tune_spec.space, sample))
    if "n_envs" in tune_spec.space:
        spec.n_envs = int(spec.hyperparams["n_envs"])
    every = spec.timesteps // tune_spec.evaluations
    spec.hyperparams["checkpoint_freq"] = every  # the ASHA rungs
    run_dir = Path(tune.get_context().get_trial_dir()) / "run"
    _set_threads(cpus)
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            train(spec.train_config(run_dir, resume=False, threads=cpus))
        except BaseException as exc:  # re-raised in the trial's thread, where Tune sees it
            box["error"] = exc

    run_dir.mkdir(parents=True, exist_ok=True)
    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    scored: set[int] = set()
    while thread.is_alive():
        thread.join(POLL_S)
        found = latest_checkpoint(run_dir)
        if found is None:
            continue
        model, norm = found
        steps = model_timesteps(model) or 0
        normalized = spec.hyperparams.get("normalize", True)
        if steps in scored or steps >= spec.timesteps or (normalized and norm is None) or not thread.is_alive():
            continue
        scored.add(steps)
        with tempfile.TemporaryDirectory() as tmp:
            snap = Path(tmp)
            shutil.copy(model, snap / "model.zip")
            shutil.copy(run_dir / "config.yml", snap / "config.yml")
            if norm is not None:
                shutil.copy(norm, snap / "vecnormalize.pkl")
            record = write_evaluation(snap, spec.eval_episodes)
        tune.report({"timesteps": steps, tune_spec.metric: _metric(record, tune_spec.metric)})
    if "error" in box:
        raise box["error"]
    record = json.loads((run_dir / "evaluation.json").read_text())
    tune.report({"timesteps": int(record["timesteps"]), tune_spec.metric: _metric(record, tune_spec.metric)})


def _search_space(space: dict[str, dict[str, list[Any]]]) -> dict[str, Any]:
    from ray import tune

    out = {}
    for name, dist in space.items():
        kind, args = next(iter(dist.items()))
        if kind == "uniform":
            out[name] = tune.uniform(*args)
        elif kind == "loguniform":
            out[name] = tune.loguniform(*args)
        elif kind == "int":
            out[name] = tune.randint(args[0], args[1] + 1)  # inclusive, as written in the grid
        else:
            out[name] = tune.choice(list(range(len(args))))
    return out


def run_tune(grid: Grid, cpus: int, max_concurrent: int, verbose: bool) -> tuple[Path, list[dict[str, Any]]]:
    """Ray Tune (Optuna searcher, ASHA) over the grid's ``tune:`` space; writes and returns the best config.

    Ray must be initialised. Returns the written YAML's path and one record per trial.

    Raises:
        RuntimeError: If no trial finished.
    """
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    ts = grid.tune
    assert ts is not None
    max_t = ts.run.timesteps
    tuner = tune.Tuner(
        tune.with_resources(tune.with_parameters(tune_trial, tune_spec=ts, cpus=cpus), {"cpu": cpus}),
        param_space=_search_space(ts.space),
        tune_config=tune.TuneConfig(
            search_alg=OptunaSearch(metric=ts.metric, mode=ts.mode, seed=ts.run.seed),
            scheduler=ASHAScheduler(
                time_attr="timesteps",
                metric=ts.metric,
                mode=ts.mode,
                max_t=max_t,
                grace_period=max_t // ts.evaluations,
                reduction_factor=ts.reduction_factor,
            ),
            num_samples=ts.num_samples,
            max_concurrent_trials=max_concurrent,
        ),
        run_config=tune.RunConfig(
            name=f"tune-{ts.run.name}-{ts.run.env_id.replace('/', '-')}",
            storage_path=str(grid.out / "tune" / "ray"),
            verbose=1 if verbose else 0,
        ),
    )
    sigint = signal.getsignal(signal.SIGINT)
    try:
        results = tuner.fit()
    finally:
        if threading.current_thread() is threading.main_thread():  # Tune leaves its own Ctrl-C handler behind
            signal.signal(signal.SIGINT, sigint)
    trials = []
    for r in results:
        metrics = r.metrics or {}
        trials.append(
            {
                "trial": metrics.get("trial_id") or (r.path or "").rstrip("/").rsplit("/", 1)[-1],
                "values": _decode(ts.space, r.config),
                "timesteps": metrics.get("timesteps"),
                ts.metric: metrics.get(ts.metric),
                "error": None if r.error is None else f"{type(r.error).__name__}: {r.error}"[:300],
            }
        )
    scored = [t for t in trials if t[ts.metric] is not None and math.isfinite(t[ts.metric])]
    if not scored:
        raise RuntimeError(
            "no trial reported a metric; see the trials' errors: " + "; ".join(str(t["error"]) for t in trials)
        )
    sign = 1.0 if ts.mode == "max" else -1.0
    # a trial that ASHA stopped early was not better than the survivors at its rung: rank the longest first
    best = max(scored, key=lambda t: (t["timesteps"] or 0, sign * t[ts.metric]))
    hp = _apply(ts.run.hyperparams, best["values"])
    # the rollout size of PPO (n_steps × n_envs) was tuned with the trials' n_envs: keep it with the rest
    hp["n_envs"] = int(hp["n_envs"]) if "n_envs" in ts.space else ts.run.n_envs
    hp.setdefault("n_timesteps", ts.run.timesteps)
    base = Path(ts.run.hyperparams_file).resolve()
    base_name = os.path.relpath(base) if base.is_relative_to(Path.cwd()) else str(base)
    space = ", ".join(f"{n} {next(iter(d))} {next(iter(d.values()))}" for n, d in ts.space.items())
    header = [
        f"# {ts.run.algo.upper()} hyperparameters tuned by `python -m rwvtol_gym.experiments {grid.path.name} --tune`:",
        "# Ray Tune with the Optuna (TPE) searcher and ASHA early stopping "
        f"(reduction factor {ts.reduction_factor}, {ts.evaluations} evaluations per trial).",
        f"# {len(trials)} trials of up to {max_t} steps (seed {ts.run.seed}); metric {ts.metric} ({ts.mode}) "
        f"from the harness, {ts.run.eval_episodes} episodes on seeds 10000..",
        f"# Best trial {best['trial']}: {ts.metric} {best[ts.metric]:.4g} at {best['timesteps']} steps.",
        f"# Search space: {space}.",
        f"# Base: {base_name}. n_timesteps is the final training budget, not the trials'.",
    ]
    ts.output.parent.mkdir(parents=True, exist_ok=True)
    ts.output.write_text("\n".join(header) + "\n" + yaml.safe_dump({ts.run.env_id: hp}, sort_keys=False))
    trials_path = ts.output.with_suffix(".trials.json")
    trials_path.write_text(json.dumps({"best": best, "trials": trials}, indent=2, default=str))
    return ts.output, trials


# ----------------------------------------------------------------------------------------------- command line


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m rwvtol_gym.experiments",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("grid", type=Path, help="grid YAML (envs, algorithms, seeds, budgets, env kwargs)")
    p.add_argument("--out", type=Path, default=None, help="root of the run directories (default: the grid's out:)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="concurrent runs on the local Ray instance (default: CPU count / --cpus-per-run)",
    )
    p.add_argument("--cpus-per-run", type=int, default=1, help="CPUs (torch and numba threads) per run (default 1)")
    p.add_argument(
        "--address",
        default=os.environ.get("RAY_ADDRESS"),
        help="Ray cluster to run on, e.g. auto or HEAD:6379 (default: $RAY_ADDRESS, else a local instance)",
    )
    p.add_argument("--connect-timeout", type=float, default=30.0, help="seconds to wait for --address (default 30)")
    p.add_argument("--sequential", action="store_true", help="no Ray: run one after another in this process")
    p.add_argument("--overwrite", action="store_true", help="retrain runs whose directory holds another config")
    p.add_argument(
        "--copy-results",
        action="store_true",
        help="send every run back through Ray to --out even where the nodes share it (default: only where not)",
    )
    p.add_argument("--only", action="append", default=None, help="glob over run names ALGO/ENV_ID/seed-K (repeatable)")
    p.add_argument("--plan", action="store_true", help="show what each run needs and exit")
    p.add_argument(
        "--prune", action="store_true", help="remove finished runs' checkpoints and tensorboard logs (not shipped)"
    )
    p.add_argument("--tune", action="store_true", help="hyperparameter search over the grid's tune: section")
    p.add_argument("--no-progress", action="store_true", help="no live progress lines")
    args = p.parse_args(argv)
    for name in ("workers", "cpus_per_run"):
        value = getattr(args, name)
        if value is not None and value < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    return args


def _ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _workers(args: argparse.Namespace) -> int:
    """Concurrent runs: ``--workers``, else as many as the machine's cores hold at ``--cpus-per-run`` each."""
    return args.workers or max(1, (os.cpu_count() or 1) // args.cpus_per_run)


def _start_ray(args: argparse.Namespace, workers: int) -> str | None:
    """Start (or join) Ray for ``workers`` runs; the engine's description, or ``None`` after printing the error."""
    try:
        return init_ray(args.address, workers * args.cpus_per_run, args.connect_timeout)
    except ConnectionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run a grid (or ``--tune``); returns 0 when every run finished, 1 when one failed, 2 for bad input."""
    args = parse_args(argv)
    command = ["python", "-m", "rwvtol_gym.experiments", *(sys.argv[1:] if argv is None else argv)]
    try:
        grid = load_grid(args.grid, args.out)
    except GridError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.tune:
        return _main_tune(args, grid)
    specs = [s for s in grid.runs if not args.only or any(fnmatch.fnmatch(s.run_id, g) for g in args.only)]
    if not specs:
        print(f"error: no run of {args.grid} matches --only {args.only}", file=sys.stderr)
        return 2
    plan = []
    for spec in specs:
        state, detail = inspect_run(spec, spec.directory(grid.out))
        if state == "mismatch" and args.overwrite:
            state, detail = "new", f"overwritten ({detail})"
        plan.append((spec, state, detail))
    refused = [(s, d) for s, state, d in plan if state == "mismatch"]
    if args.plan or refused:
        for spec, state, detail in plan:
            print(f"{state:<9}{spec.run_id}" + (f"  ({detail})" if detail else ""))
    if refused:
        sys.stdout.flush()
        print(
            f"error: {len(refused)} run directory(ies) under {grid.out} hold another config; "
            "use --overwrite to retrain them, or another --out",
            file=sys.stderr,
        )
        return 2
    if args.plan:
        return 0

    t0 = time.perf_counter()
    results: dict[str, RunResult] = {}
    jobs = []
    grid.out.mkdir(parents=True, exist_ok=True)
    token_path = grid.out / TOKEN_NAME
    token = secrets.token_hex(16)
    for spec, state, _ in plan:
        run_dir = spec.directory(grid.out)
        if state == "done":
            results[spec.run_id] = _result_of_finished(spec, run_dir)
            continue
        archive = None
        if state in ("resume", "evaluate") and (args.copy_results or args.address):
            archive = _pack(run_dir)  # for a node that does not see this directory
        jobs.append(
            RunJob(
                spec,
                str(run_dir),
                state,
                token,
                str(token_path),
                args.copy_results,
                args.cpus_per_run,
                command,
                archive,
            )
        )
    print(
        f"{args.grid}: {len(specs)} runs, {len(specs) - len(jobs)} already finished, {len(jobs)} to run -> {grid.out}"
    )

    engine = "all finished before"
    if jobs:
        use_ray = not args.sequential and _ray_available()
        if not args.sequential and not use_ray:
            print("Ray is not installed (pip install -e .[ray]): running the grid sequentially in this process")
        workers = _workers(args)
        engine = "sequential (this process)"
        if use_ray:
            if args.address and args.workers:
                print("--workers is ignored with --address: the cluster's CPUs decide the concurrency")
            engine = _start_ray(args, workers)
            if engine is None:
                return 2
        print(f"engine: {engine}")
        token_path.write_text(token)
        view = ProgressView([j.spec for j in jobs], enabled=not args.no_progress)

        def on_result(result: RunResult) -> None:
            if result.archive is not None:
                _unpack(result.archive, grid.out / result.run)
                result.archive = None
                _rewrite_card(grid.out / result.run)
            results[result.run] = result
            view.finish(result)

        try:
            if use_ray:
                run_on_ray(jobs, view, on_result, args.cpus_per_run)
            else:
                run_sequential(jobs, view, on_result)
        except KeyboardInterrupt:
            for job in jobs:
                results.setdefault(job.spec.run_id, RunResult(run=job.spec.run_id, status="interrupted"))
        finally:
            view.close()
            token_path.unlink(missing_ok=True)
            if use_ray:
                import ray

                ray.shutdown()
    ordered = [results[s.run_id] for s in specs]
    if args.prune:
        for spec, result in zip(specs, ordered, strict=True):
            if result.status in ("finished", "resumed", "evaluated", "skipped"):
                prune_run(spec.directory(grid.out))
    wall = time.perf_counter() - t0
    md, js = write_summary(grid, ordered, engine, wall)
    print(md.read_text(), end="")
    print(f"summary: {md} and {js}")
    if any(r.status == "interrupted" for r in ordered):
        return 130
    return 1 if any(r.status == "failed" for r in ordered) else 0


def _main_tune(args: argparse.Namespace, grid: Grid) -> int:
    if grid.tune is None:
        print(f"error: {args.grid} has no tune: section", file=sys.stderr)
        return 2
    if args.sequential or not _ray_available():
        print("error: --tune needs Ray Tune: pip install -e .[ray]", file=sys.stderr)
        return 2
    workers = _workers(args)
    engine = _start_ray(args, workers)
    if engine is None:
        return 2
    print(f"engine: {engine}")
    import ray

    try:
        output, trials = run_tune(grid, args.cpus_per_run, workers, verbose=not args.no_progress)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        ray.shutdown()
    metric = grid.tune.metric
    for t in trials:
        value = "–" if t[metric] is None else f"{t[metric]:.4g}"
        print(
            f"  {t['trial']}: {metric} {value} at {t['timesteps']} steps  {t['values']}"
            + (f"  {t['error']}" if t["error"] else "")
        )
    print(f"best config: {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Model cards for the shipped agents, and Hugging Face Hub folders in the layout huggingface_sb3 uploads.

Usage::

    python -m rwvtol_gym.hub cards            # (re)write README.md in every finished run of agents/
    python -m rwvtol_gym.hub cards --check    # exit 1 where a card is missing or out of date (CI)
    python -m rwvtol_gym.hub package agents/ppo/rwvtol/Hexacopter-Hover-v1/seed-0 --out hub/hexa-hover

A card is generated from the run's files and nothing else: ``config.yml`` (env id, env_kwargs, algorithm,
hyperparameters), ``evaluation.json`` (the harness's figures, the episodes and reset seeds they came from),
``command.txt`` and the run's place in ``agents/<recipe>/<env id>/seed-<k>/``. Its YAML front matter is the
Hugging Face model-card metadata that ``huggingface_sb3.package_to_hub`` writes (``library_name:
stable-baselines3``, the env id and RL tags, a ``model-index`` whose metrics are the evaluation's), so the Hub
lists the agent with its figures. A finished run is one with ``model.zip``, ``config.yml`` and
``evaluation.json`` (training writes the last one at the end).

``package`` assembles a folder to upload as it is: the model named after huggingface_sb3's naming scheme
(``ModelName``: ``<recipe>-<env id with / as ->``, e.g. ``ppo-rwvtol-Hexacopter-Hover-v1.zip``),
``vec_normalize.pkl``, ``config.json`` (the SB3 model's ``data`` with its ``system_info``, as huggingface_sb3
writes it), ``config.yml`` and ``env_kwargs.yml`` (the run's config, and its env options as rl-baselines3-zoo
stores them), ``results.json`` (``mean_reward``/``std_reward`` with the episode count and the harness's
figures), ``evaluation.json`` and the card. Nothing is uploaded here; the command prints the one line that does
it with ``huggingface_hub`` (not a dependency of this package)::

    python -c "from huggingface_hub import HfApi; api = HfApi(); api.create_repo('ORG/NAME', exist_ok=True); \\
        api.upload_folder(repo_id='ORG/NAME', folder_path='hub/hexa-hover')"
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from rwvtol_gym.evaluation import STRICT_ATTITUDE, STRICT_POSITION, SUCCESS_ATTITUDE, SUCCESS_POSITION
from rwvtol_gym.policies import AGENTS_DIR

#: Tags every card carries, those of huggingface_sb3's ``generate_metadata`` after the env id, plus the project's.
TAGS = ("deep-reinforcement-learning", "reinforcement-learning", "stable-baselines3", "rwvtol-gym")
#: The model-index metrics: (type, name, aggregate key, statistic or None for a rate).
METRICS = (
    ("success_rate", "success rate", "success_rate", None),
    ("strict_success_rate", "strict success rate", "strict_success_rate", None),
    ("failure_rate", "failure rate", "failure_rate", None),
    ("final_position_error", "mean final position error (m)", "final_position_error", "mean"),
    ("final_attitude_error", "mean final attitude error (rad)", "final_attitude_error", "mean"),
    ("rms_position_error", "mean RMS position error (m)", "rms_position_error", "mean"),
    ("rms_attitude_error", "mean RMS attitude error (rad)", "rms_attitude_error", "mean"),
)
#: The rates of the card's first table (aggregate keys).
RATES = ("success_rate", "strict_success_rate", "failure_rate")
#: The error rows of the card's evaluation table: (aggregate key, label, unit).
ERRORS = (
    ("final_position_error", "final position error", "m"),
    ("final_attitude_error", "final attitude error", "rad"),
    ("rms_position_error", "RMS position error", "m"),
    ("rms_attitude_error", "RMS attitude error", "rad"),
    ("max_position_error", "max position error", "m"),
    ("episode_return", "episode return", ""),
)
CARD = "README.md"
_SEED_DIR = re.compile(r"^seed-(\d+)$")


@dataclass(frozen=True)
class Run:
    """A finished run directory, read.

    Attributes:
        path: The run directory.
        config: Its ``config.yml``.
        evaluation: Its ``evaluation.json``.
        recipe: The recipe's name (the ``agents/<recipe>/`` directory, e.g. ``ppo-dr``; else the algorithm).
        relpath: ``<recipe>/<env id>/seed-<k>``, its path under an agents directory such as
            :data:`~rwvtol_gym.policies.AGENTS_DIR` (``None`` for a run outside that layout).
        command: Its ``command.txt`` (``None`` when there is none).
    """

    path: Path
    config: dict[str, Any]
    evaluation: dict[str, Any]
    recipe: str
    relpath: str | None
    command: str | None

    @property
    def env_id(self) -> str:
        """The env the agent was trained and evaluated on."""
        return self.config["env_id"]

    @property
    def algo(self) -> str:
        """The algorithm's class name (``PPO``, ``SAC``, ``TD3``, ``TQC``, ``CrossQ``, ``RecurrentPPO``)."""
        from rwvtol_gym.training import algo_class

        return algo_class(str(self.config["algo"])).__name__

    @property
    def algo_package(self) -> str:
        """The package that holds the algorithm: ``stable_baselines3`` or ``sb3_contrib``."""
        from rwvtol_gym.training import algo_class

        return algo_class(str(self.config["algo"])).__module__.split(".")[0]

    @property
    def seed(self) -> int:
        """The training seed."""
        return int(self.config["seed"])

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The training env's keyword arguments (``{}``: the registered defaults)."""
        return self.config.get("env_kwargs") or {}

    @property
    def model_name(self) -> str:
        """huggingface_sb3's ``ModelName(recipe, EnvironmentName(env_id))``: ``<recipe>-<env id, / as ->``."""
        return f"{self.recipe}-{self.env_id.replace('/', '-')}"

    @property
    def normalizes(self) -> bool:
        """Whether the agent needs its ``VecNormalize`` statistics."""
        return bool(self.config.get("normalize", True))


def read_run(run_dir: str | Path) -> Run:
    """Read a finished run (``model.zip``, ``config.yml``, ``evaluation.json``).

    Raises:
        FileNotFoundError: Naming the first of those files that is missing.
        ValueError: If ``evaluation.json`` is of another env than ``config.yml``.
    """
    path = Path(run_dir)
    for name in ("model.zip", "config.yml", "evaluation.json"):
        if not (path / name).is_file():
            raise FileNotFoundError(f"not a finished run: {path / name} is missing")
    config = yaml.safe_load((path / "config.yml").read_text())
    evaluation = json.loads((path / "evaluation.json").read_text())
    if evaluation.get("env_id") != config.get("env_id"):
        raise ValueError(f"{path}: evaluation.json is of {evaluation.get('env_id')}, config.yml of {config['env_id']}")
    env_parts = str(config["env_id"]).split("/")
    parents = path.resolve().parents
    # <agents>/<recipe>/<env id>/seed-<k>: the recipe directory sits above the env id's components.
    in_layout = bool(_SEED_DIR.match(path.name)) and len(parents) > len(env_parts)
    if in_layout and [p.name for p in parents[: len(env_parts)]][::-1] == env_parts:
        recipe = parents[len(env_parts)].name
        relpath: str | None = "/".join([recipe, *env_parts, path.name])
    else:
        recipe, relpath = str(config["algo"]).lower(), None
    command = (path / "command.txt").read_text().strip() if (path / "command.txt").is_file() else None
    return Run(path, config, evaluation, recipe, relpath, command)


def finished_runs(agents_dir: str | Path = AGENTS_DIR) -> list[Path]:
    """Every finished run directory (``seed-<k>`` with ``model.zip``, ``config.yml``, ``evaluation.json``), sorted.

    Runs in progress (no ``evaluation.json`` yet) and anything under a ``checkpoints/`` directory are left out.
    """
    runs = []
    for evaluation in Path(agents_dir).rglob("evaluation.json"):
        run = evaluation.parent
        in_layout = _SEED_DIR.match(run.name) and "checkpoints" not in run.parts
        if in_layout and (run / "model.zip").is_file() and (run / "config.yml").is_file():
            runs.append(run)
    return sorted(runs)


def metric_value(run: Run, key: str, statistic: str | None) -> float | None:
    """One figure of the run's ``evaluation.json`` aggregate: a rate, or ``statistic`` of an error.

    ``None`` where the record has no such figure (the strict success rate came after the first runs) or it is
    ``null`` there.
    """
    value = run.evaluation["aggregate"].get(key)
    return value if statistic is None or value is None else value.get(statistic)


def card_metadata(run: Run) -> dict[str, Any]:
    """The card's front matter: huggingface_sb3's ``generate_metadata`` format with the harness's metrics.

    ``model-index`` follows ``huggingface_hub.repocard.metadata_eval_result`` (task and dataset, then one entry
    per metric); ``mean_reward`` is the string ``"<mean> +/- <std>"`` as huggingface_sb3 writes it, the other
    values are the numbers of ``evaluation.json`` unrounded; a figure the record lacks is left out.
    """
    ret = run.evaluation["aggregate"]["episode_return"]
    metrics = [_metric("mean_reward", "mean_reward", f"{ret['mean']:.2f} +/- {ret['std']:.2f}")]
    for kind, name, key, stat in METRICS:
        value = metric_value(run, key, stat)
        if value is not None:
            metrics.append(_metric(kind, name, value))
    return {
        "library_name": "stable-baselines3",
        "tags": [run.env_id, *TAGS],
        "model-index": [
            {
                "name": run.algo,
                "results": [
                    {
                        "task": {"type": "reinforcement-learning", "name": "reinforcement-learning"},
                        "dataset": {"name": run.env_id, "type": run.env_id},
                        "metrics": metrics,
                    }
                ],
            }
        ],
    }


def _metric(kind: str, name: str, value: Any) -> dict[str, Any]:
    return {"type": kind, "value": value, "name": name, "verified": False}


def fmt(value: float | None, percent: bool = False) -> str:
    """A figure as the card prints it: four significant digits (a rate in per cent), ``n/a`` for ``null``."""
    if value is None:
        return "n/a"
    return f"{100 * value:.4g} %" if percent else f"{value:.4g}"


def seed_range(seeds: list[int]) -> str:
    """``10000–10019`` for consecutive seeds, else the list."""
    if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}–{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return ", ".join(map(str, seeds))


def model_card(run: Run, layout: str = "run") -> str:
    """The model card (front matter and Markdown) of a run.

    Args:
        run: The run.
        layout: ``"run"`` for the card in the run directory (loading from ``agents/``), ``"hub"`` for the
            card of a :func:`package` folder (loading the uploaded files from the Hub).
    """
    if layout not in ("run", "hub"):
        raise ValueError(f"layout must be 'run' or 'hub', got {layout!r}")
    ev, agg = run.evaluation, run.evaluation["aggregate"]
    rates = [metric_value(run, key, None) for key in RATES]
    front = yaml.safe_dump(card_metadata(run), sort_keys=False, allow_unicode=True)
    lines = [
        f"---\n{front}---",
        "",
        f"# {run.algo} agent for `{run.env_id}` (training seed {run.seed})",
        "",
        f"A [Stable-Baselines3](https://github.com/DLR-RM/stable-baselines3) {run.algo} agent (recipe "
        f"`{run.recipe}`) trained with rwvtol-gym's `train.py` on `{run.env_id}`, training seed {run.seed}, "
        f"for {ev['timesteps']:,} steps.",
        "",
        "Generated by `python -m rwvtol_gym.hub cards` from the run's `config.yml` and `evaluation.json`: "
        "edit those (or retrain), never this file.",
        "",
        "## Evaluation",
        "",
        f"{agg['episodes']} episodes on reset seeds {seed_range(ev['seeds'])}, "
        f"{'deterministic' if ev['deterministic'] else 'stochastic'} actions, on the training env (its "
        "`env_kwargs` below), scored by `rwvtol_gym.evaluation` after training (`evaluation.json`). "
        f"Success: no crash and a final position error below {SUCCESS_POSITION} m and attitude error below "
        f"{SUCCESS_ATTITUDE} rad; strict success: below {STRICT_POSITION} m and {STRICT_ATTITUDE} rad."
        + (" n/a: a figure this record does not hold (it predates it)." if None in rates else ""),
        "",
        "| success | strict success | failure (crash, out of bounds) |",
        "|---|---|---|",
        "| " + " | ".join(fmt(rate, True) for rate in rates) + " |",
        "",
        "| per episode | mean | median | std | worst 10 % |",
        "|---|---|---|---|---|",
    ]
    for key, label, unit in ERRORS:
        name = f"{label} ({unit})" if unit else label
        figures = (fmt(metric_value(run, key, s)) for s in ("mean", "median", "std", "worst10"))
        lines.append(f"| {name} | " + " | ".join(figures) + " |")
    lines += [
        "",
        "## Environment",
        "",
        f"`gym.make({run.env_id!r}, **env_kwargs)` with the run's `env_kwargs`"
        + (":" if run.env_kwargs else ": none (the registered defaults)."),
    ]
    if run.env_kwargs:
        lines += ["", "```yaml", yaml.safe_dump(run.env_kwargs, sort_keys=False).rstrip(), "```"]
    lines += _training_section(run)
    lines += _usage_section(run, layout)
    return "\n".join(lines) + "\n"


def _training_section(run: Run) -> list[str]:
    from rwvtol_gym.training import policy_class_name

    cfg = run.config
    normalize = cfg.get("normalize")
    lines = [
        "",
        "## Training",
        "",
        "| setting | value |",
        "|---|---|",
        f"| algorithm | {run.algo} (`{policy_class_name(cfg)}`) |",
        f"| training seed | {run.seed} |",
        f"| vehicles in the batch (`n_envs`) | {cfg.get('n_envs')} |",
        f"| budget / trained steps | {cfg.get('timesteps'):,} / {run.evaluation['timesteps']:,} |",
        f"| `VecNormalize` | {json.dumps(normalize) if normalize else 'no'} |",
    ]
    for key, value in (cfg.get("hyperparams") or {}).items():
        lines.append(f"| `{key}` | `{json.dumps(value)}` |")
    if cfg.get("curriculum"):
        lines.append(f"| curriculum | `{json.dumps(cfg['curriculum'])}` |")
    if cfg.get("train_episode_steps"):
        lines.append(f"| training episodes (`train_episode_steps`) | {cfg['train_episode_steps']} control steps |")
    selection = run.path / "selection.json"
    if cfg.get("select_best") and selection.is_file():
        record = json.loads(selection.read_text())
        first, last = record["score"]["seeds"]
        lines.append(
            f"| shipped snapshot (`select_best`) | step {record['selected_timesteps']:,} of "
            f"{record['trained_timesteps']:,}, the best on held-out episodes (seeds {first}..{last}) |"
        )
    if run.relpath is not None:
        # every shipped run is in agents/grid.yml, which retrains it from the committed recipe files (a recorded
        # command line may name a copy of them)
        retrain = f"python -m rwvtol_gym.experiments agents/grid.yml --only '{run.relpath}' --overwrite"
        lines += ["", "A shipped agent is retrained (its directory replaced) from a clone of the repository by:", "",
                  "```bash", retrain, "```"]  # fmt: skip
    if run.command:
        command = run.command if run.command.startswith("python") else f"python {run.command}"
        lines += ["", "Command line as recorded (`command.txt`):", "", "```bash", command, "```"]
    return lines


def _usage_section(run: Run, layout: str) -> list[str]:
    algo = run.algo
    stack = int(run.config.get("frame_stack") or 1)
    # a frame-stacked agent acts on its last K normalised observations (training stacked after normalising)
    stacking = [f"venv = VecFrameStack(venv, {stack})  # the agent acts on its last {stack} observations"] * (stack > 1)
    vec_imports = "VecFrameStack, VecNormalize" if stack > 1 else "VecNormalize"
    if layout == "hub":
        norm = (
            [
                'venv = VecNormalize.load(load_from_hub(repo_id, "vec_normalize.pkl"), venv)',
                "venv.training, venv.norm_reward = False, False  # evaluate: freeze the statistics",
            ]
            if run.normalizes
            else []
        ) + stacking
        code = [
            "import yaml",
            "from huggingface_sb3 import load_from_hub",
            f"from {run.algo_package} import {algo}",
            f"from stable_baselines3.common.vec_env import {vec_imports}",
            "from rwvtol_gym.envs.sb3 import make_sb3_vec_env",
            "",
            'repo_id = "ORG/NAME"  # where this folder was uploaded',
            'config = yaml.safe_load(open(load_from_hub(repo_id, "config.yml")))',
            'venv = make_sb3_vec_env(config["env_id"], n_envs=1, seed=0, **config["env_kwargs"])',
            *norm,
            f'model = {algo}.load(load_from_hub(repo_id, "{run.model_name}.zip"), device="cpu")',
            "obs = venv.reset()",
            "action, _ = model.predict(obs, deterministic=True)",
        ]
        return [
            "",
            "## Usage",
            "",
            "`pip install rwvtol-gym[train] huggingface_sb3`, then (the agent sees normalised observations: load "
            "its statistics with it, frozen, on the env of its `env_kwargs`):",
            "",
            "```python",
            *code,
            "```",
        ]
    run_expr = f'AGENTS_DIR / "{run.relpath}"' if run.relpath else repr(str(run.path))
    run_arg = f"agents/{run.relpath}" if run.relpath else run.path.as_posix()
    load = [
        "import gymnasium as gym",
        "from rwvtol_gym.policies import AGENTS_DIR  # the repository's agents/, or the wheel's copy",
        "from rwvtol_gym.training import load_agent",
        "",
        f"agent = load_agent({run_expr})  # model + statistics + config",
        "env = gym.make(agent.env_id, **agent.env_kwargs)  # the training env",
        "obs, _ = env.reset(seed=0)",
        "action, _ = agent.predict(obs)  # normalises, then SB3's predict",
    ]
    if stack > 1 or run.config.get("algo") == "recurrentppo":
        load += ["# it has memory: pass back the returned state, and episode_start=True at each new episode"]
    norm = (
        [
            'venv = VecNormalize.load(str(run / "vecnormalize.pkl"), venv)',
            "venv.training, venv.norm_reward = False, False  # evaluate: freeze the statistics",
        ]
        if run.normalizes
        else []
    ) + stacking
    plain = [
        "import yaml",
        f"from {run.algo_package} import {algo}",
        f"from stable_baselines3.common.vec_env import {vec_imports}",
        "from rwvtol_gym.envs.sb3 import make_sb3_vec_env",
        "from rwvtol_gym.policies import AGENTS_DIR",
        "",
        f"run = {run_expr}",
        'config = yaml.safe_load((run / "config.yml").read_text())',
        'venv = make_sb3_vec_env(config["env_id"], n_envs=1, seed=0, **config["env_kwargs"])',
        *norm,
        f'model = {algo}.load(str(run / "model.zip"), device="cpu")',
        "obs = venv.reset()",
        "action, _ = model.predict(obs, deterministic=True)",
    ]
    return [
        "",
        "## Usage",
        "",
        "With rwvtol-gym (`pip install rwvtol-gym[train]`; the wheel ships this directory):",
        "",
        "```python",
        *load,
        "```",
        "",
        "Plain SB3: the agent sees normalised observations, so load its `VecNormalize` statistics with it, "
        "frozen (`training=False`, `norm_reward=False`), on the env of the run's `env_kwargs`:",
        "",
        "```python",
        *plain,
        "```",
        "",
        f"To publish it: `python -m rwvtol_gym.hub package {run_arg} --out DIR` writes the folder "
        "huggingface_sb3 uploads (see the project README).",
    ]


def write_cards(agents_dir: str | Path = AGENTS_DIR, check: bool = False) -> list[Path]:
    """Write the card of every finished run (:func:`finished_runs`); return the cards that changed.

    Args:
        agents_dir: Root of the agent directories.
        check: Only compare: return the cards that are missing or differ, and write nothing.
    """
    changed = []
    for run_dir in finished_runs(agents_dir):
        card, text = run_dir / CARD, model_card(read_run(run_dir))
        if card.is_file() and card.read_text() == text:
            continue
        changed.append(card)
        if not check:
            card.write_text(text)
    return changed


def sb3_config(model_zip: Path) -> dict[str, Any]:
    """huggingface_sb3's ``config.json``: the SB3 zip's ``data`` with its ``system_info`` (of the training machine)."""
    with zipfile.ZipFile(model_zip) as archive:
        data = json.loads(archive.read("data"))
        names = archive.namelist()
        info = archive.read("system_info.txt").decode() if "system_info.txt" in names else ""
    system_info = {}
    for line in info.splitlines():
        key, sep, value = line.lstrip("- ").partition(":")
        if sep:
            system_info[key.strip()] = value.strip()
    data["system_info"] = system_info
    return data


def results(run: Run) -> dict[str, Any]:
    """huggingface_sb3's ``results.json`` from ``evaluation.json``, with the harness's figures and seeds.

    huggingface_sb3 also writes ``eval_datetime``; ``evaluation.json`` does not record one, so it is left out.
    """
    ret = run.evaluation["aggregate"]["episode_return"]
    return {
        "mean_reward": ret["mean"],
        "std_reward": ret["std"],
        "is_deterministic": run.evaluation["deterministic"],
        "n_eval_episodes": run.evaluation["aggregate"]["episodes"],
        "eval_seeds": run.evaluation["seeds"],
        "metrics": {kind: metric_value(run, key, stat) for kind, _, key, stat in METRICS},
    }


def upload_command(folder: str | Path, repo_id: str) -> str:
    """The one line that uploads a :func:`package` folder with ``huggingface_hub`` (not run here)."""
    return (
        f'python -c "from huggingface_hub import HfApi; api = HfApi(); '
        f"api.create_repo('{repo_id}', exist_ok=True); "
        f"api.upload_folder(repo_id='{repo_id}', folder_path='{Path(folder).as_posix()}')\""
    )


def package(run_dir: str | Path, out: str | Path, overwrite: bool = False) -> Path:
    """Assemble the Hub folder of a finished run in ``out`` (see the module docstring for its files).

    Args:
        run_dir: A finished run directory.
        out: The folder to write (created; it must be empty unless ``overwrite``).
        overwrite: Write into a folder that already has files.

    Returns:
        ``out``.

    Raises:
        FileExistsError: If ``out`` has files and ``overwrite`` is false.
        FileNotFoundError: If the run is not finished, or a normalising run has no ``vecnormalize.pkl``.
    """
    run, out = read_run(run_dir), Path(out)
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"{out} is not empty (pass overwrite=True / --overwrite to write into it)")
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run.path / "model.zip", out / f"{run.model_name}.zip")
    if run.normalizes:
        stats = run.path / "vecnormalize.pkl"
        if not stats.is_file():
            raise FileNotFoundError(f"{stats} is missing (the run used VecNormalize)")
        shutil.copyfile(stats, out / "vec_normalize.pkl")
    shutil.copyfile(run.path / "config.yml", out / "config.yml")
    shutil.copyfile(run.path / "evaluation.json", out / "evaluation.json")
    (out / "env_kwargs.yml").write_text(yaml.safe_dump(run.env_kwargs, sort_keys=False))
    (out / "config.json").write_text(json.dumps(sb3_config(run.path / "model.zip"), indent=2))
    (out / "results.json").write_text(json.dumps(results(run), indent=2))
    (out / CARD).write_text(model_card(run, layout="hub"))
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: ``cards [--agents DIR] [--check]`` or ``package RUN_DIR --out DIR [--repo-id ID]``."""
    parser = argparse.ArgumentParser(
        prog="python -m rwvtol_gym.hub", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    cards = sub.add_parser("cards", help="(re)write the model card README.md of every finished run")
    cards.add_argument("--agents", type=Path, default=AGENTS_DIR, help="root of the agent directories")
    cards.add_argument("--check", action="store_true", help="only compare; exit 1 where a card is missing or differs")
    pack = sub.add_parser("package", help="assemble the Hugging Face Hub folder of one finished run")
    pack.add_argument("run_dir", type=Path, help="a finished run directory (agents/<recipe>/<env id>/seed-<k>)")
    pack.add_argument("--out", type=Path, required=True, help="folder to write (empty or new)")
    pack.add_argument("--overwrite", action="store_true", help="write into a folder that already has files")
    pack.add_argument(
        "--repo-id",
        default=None,
        help="Hub repo id of the printed upload command (default ORG/<model name>-seed-<k>)",
    )
    ns = parser.parse_args(argv)
    if ns.command == "cards":
        changed = write_cards(ns.agents, check=ns.check)
        for card in changed:
            print(f"{'missing or differs' if ns.check else 'wrote'}: {card}")
        return 1 if ns.check and changed else 0
    try:
        out = package(ns.run_dir, ns.out, overwrite=ns.overwrite)
    except (FileExistsError, FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    run = read_run(ns.run_dir)
    repo_id = ns.repo_id or f"ORG/{run.model_name}-seed-{run.seed}"
    print(f"wrote {out} ({', '.join(sorted(p.name for p in out.iterdir()))})")
    print("upload it (not run here; needs `pip install huggingface_hub` and `huggingface-cli login`):")
    print(f"  {upload_command(out, repo_id)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

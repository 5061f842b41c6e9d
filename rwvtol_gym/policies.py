"""The policies the benchmark tables compare: the report's controller and every shipped agent, by seed.

Shipped agents live in ``agents/<algo>/<env id>/seed-<k>/`` (a run directory of :mod:`rwvtol_gym.training`;
the experiment runner writes the same layout), so every figure can name the training seeds behind it. This
module is the one place in ``rwvtol_gym`` that imports the ``baselines`` package (lazily): it sits at the top
of the stack with the benchmark and robustness commands that use it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym


def _agents_dir() -> Path:
    """The shipped agents: the wheel's packaged copy where there is one, else the checkout's ``agents/``.

    An installed wheel carries them as package data in ``rwvtol_gym/agents/`` (``pyproject.toml`` maps
    ``rwvtol_gym.agents`` to the repository's ``agents/``); a checkout or an editable install has no such
    directory and reads the repository's own ``agents/`` next to the package.
    """
    package = Path(__file__).resolve().parent
    packaged = package / "agents"
    return packaged if packaged.is_dir() else package.parent / "agents"


#: The agents shipped with the repository (in a checkout) or with the wheel (installed).
AGENTS_DIR = _agents_dir()
_SEED_DIR = re.compile(r"^seed-(\d+)$")


@dataclass(frozen=True)
class Entry:
    """One policy to score on one env.

    Attributes:
        env_id: The env.
        label: ``"baseline"`` or the algorithm's directory name in upper case (``"PPO"``, ``"PPO-DR"``).
        policy: Anything with SB3's ``predict``.
        seed: The training seed of an agent; ``None`` for a classical controller.
        run_dir: The agent's run directory; ``None`` for a classical controller.
    """

    env_id: str
    label: str
    policy: Any
    seed: int | None = None
    run_dir: Path | None = None


def shipped_agents(env_id: str, agents_dir: Path = AGENTS_DIR) -> dict[str, dict[int, Path]]:
    """Run directories of the agents for ``env_id``: label → {training seed → ``<algo>/<env id>/seed-<k>``}.

    Only complete runs count (a ``model.zip`` in the seed directory). Seeds are sorted.
    """
    found: dict[str, dict[int, Path]] = {}
    if not agents_dir.is_dir():
        return found
    for algo_dir in sorted(p for p in agents_dir.iterdir() if p.is_dir() and p.name != "hyperparams"):
        env_dir = algo_dir / env_id
        if not env_dir.is_dir():
            continue
        seeds = {}
        for run in env_dir.iterdir():
            match = _SEED_DIR.match(run.name)
            if match and (run / "model.zip").is_file():
                seeds[int(match.group(1))] = run
        if seeds:
            found[algo_dir.name.upper()] = dict(sorted(seeds.items()))
    return found


def policies_for(env_id: str, agents_dir: Path = AGENTS_DIR, first_seed_only: bool = False) -> list[Entry]:
    """The report's baseline for the env's vehicle, then every shipped agent of every training seed.

    Args:
        env_id: A registered ``rwvtol/*`` id.
        agents_dir: Root of the agent directories.
        first_seed_only: Only the lowest training seed of each algorithm (for expensive sweeps).
    """
    from baselines import make_baseline  # top of the stack: see the module docstring
    from rwvtol_gym.training import load_agent

    entries = [Entry(env_id, "baseline", make_baseline(gym.make(env_id)))]
    for label, runs in shipped_agents(env_id, agents_dir).items():
        for seed, run in runs.items():
            entries.append(Entry(env_id, label, load_agent(run), seed, run))
            if first_seed_only:
                break
    return entries

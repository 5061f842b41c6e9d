"""The policies the benchmark tables compare: the report's controller, its fair rival and every shipped agent.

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

from rwvtol_gym.disturbances import resolve
from rwvtol_gym.evaluate import policy_env_kwargs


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
#: Label of the report's controller (:func:`baselines.make_baseline`) in every table and plot.
REPORT_LABEL = "baseline"
#: Label of the fair classical rival with integral action (:func:`baselines.make_rival`).
RIVAL_LABEL = "rival"


@dataclass(frozen=True)
class Entry:
    """One policy to score on one env.

    Attributes:
        env_id: The env.
        label: ``"baseline"`` (the report's controller), ``"rival"`` (the fair rival with integral action) or
            the algorithm's directory name in upper case (``"PPO"``, ``"PPO-DR"``).
        policy: Anything with SB3's ``predict``.
        seed: The training seed of an agent; ``None`` for a classical controller.
        run_dir: The agent's run directory; ``None`` for a classical controller.
        randomised: Whether the agent was trained with randomised physical parameters (its run's
            ``env_kwargs["disturbances"]`` randomises some); ``False`` for a classical controller.
    """

    env_id: str
    label: str
    policy: Any
    seed: int | None = None
    run_dir: Path | None = None
    randomised: bool = False

    @property
    def classical(self) -> bool:
        """Whether the policy is a classical controller (no training seed)."""
        return self.seed is None

    def env_kwargs(self, disturbances: Any = None) -> dict[str, Any]:
        """The env keyword arguments to score the policy under ``disturbances`` (a condition name or options).

        An agent keeps its run's other ``env_kwargs`` (observation options such as ``integral_observation``
        change what it sees); its training disturbances are replaced by the condition's. A classical
        controller gets the condition alone.
        """
        kwargs = {k: v for k, v in policy_env_kwargs(self.policy).items() if k != "disturbances"}
        if disturbances is not None:
            kwargs["disturbances"] = disturbances
        return kwargs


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


def is_randomised(agent: Any) -> bool:
    """Whether a loaded agent was trained with randomised physical parameters (from its run ``env_kwargs``)."""
    return resolve(policy_env_kwargs(agent).get("disturbances")).has_randomisation


def policies_for(
    env_id: str, agents_dir: Path = AGENTS_DIR, seeds_per_agent: int | None = None, rival: bool = True
) -> list[Entry]:
    """The report's baseline for the env's vehicle, its fair rival, then the shipped agents by training seed.

    Args:
        env_id: A registered ``rwvtol/*`` id.
        agents_dir: Root of the agent directories.
        seeds_per_agent: Only the lowest this many training seeds of each algorithm (for expensive sweeps);
            ``None``: every seed.
        rival: Include the fair classical rival (:func:`baselines.make_rival`).

    Raises:
        ValueError: If ``seeds_per_agent`` is not a positive integer or ``None``.
    """
    from baselines import make_baseline, make_rival  # top of the stack: see the module docstring
    from rwvtol_gym.training import load_agent

    if seeds_per_agent is not None and (isinstance(seeds_per_agent, bool) or seeds_per_agent < 1):
        raise ValueError(f"seeds_per_agent must be a positive integer or None, got {seeds_per_agent!r}")
    entries = [Entry(env_id, REPORT_LABEL, make_baseline(gym.make(env_id)))]
    if rival:
        entries.append(Entry(env_id, RIVAL_LABEL, make_rival(gym.make(env_id))))
    for label, runs in shipped_agents(env_id, agents_dir).items():
        for seed, run in list(runs.items())[:seeds_per_agent]:
            agent = load_agent(run)
            entries.append(Entry(env_id, label, agent, seed, run, randomised=is_randomised(agent)))
    return entries


def single_threaded_torch() -> None:
    """Run torch on one thread (when it is installed): the fastest for the harness's small batches.

    The agents' MLPs see at most a few dozen rows per step; torch's worker threads then spin against each
    other and against any other load on the machine (measured on 2 busy cores: 36 s for one 20-episode
    cell of TiltQuad-Track PPO on torch's default 2 threads, 1.2 s on one).
    """
    try:
        import torch
    except ImportError:  # no agents without torch: nothing to tune
        return
    torch.set_num_threads(1)

"""rl-baselines3-zoo support: its config files generated from the project's recipes, and its scripts run on the ids.

The recipes in ``agents/hyperparams/<name>.yml`` (the format of :func:`rwvtol_gym.training.load_hyperparams`:
a ``default:`` entry, per-env overrides, plain YAML values) are the one source. The zoo reads another format
(one entry per env id, Python strings it evaluates itself, its own names for schedules, action noise and
callbacks), so ``agents/hyperparams/zoo/<name>.yml`` is generated from them::

    python -m rwvtol_gym.zoo write-hyperparams          # rewrite agents/hyperparams/zoo/*.yml
    python -m rwvtol_gym.zoo write-hyperparams --check  # exit 1 if a committed file differs (CI)

Any zoo script runs on the rwvtol ids through this module, which registers them first (``rl_zoo3.record_video``
has no ``--gym-packages`` option, so run directly it cannot find them)::

    python -m rwvtol_gym.zoo train --algo ppo --env rwvtol/Hexacopter-Hover-v1 \\
        --conf-file agents/hyperparams/zoo/ppo.yml
    python -m rwvtol_gym.zoo enjoy --algo ppo --env rwvtol/Hexacopter-Hover-v1 -f logs
    python -m rwvtol_gym.zoo record_video --algo ppo --env rwvtol/Hexacopter-Hover-v1 -f logs -n 500

What does not carry over: the recipes' ``eval_freq`` and ``checkpoint_freq`` are the zoo's ``--eval-freq`` and
``--save-freq`` flags, not config keys, so they are left out, and ``select_best`` has no counterpart (the zoo
saves its own ``best_model.zip``, by mean return, beside the last model), nor has TD3's ``action_smoothness``
(the zoo's TD3 has no CAPS terms, so the exported config trains plain TD3); the zoo builds its training env from
``gym.make`` copies (``DummyVecEnv``), not the batched env of :mod:`rwvtol_gym.training`, so it trains slower,
on the same dynamics. ``enjoy`` makes its env with the config's ``env_kwargs`` (reward weights, disturbances);
``record_video`` only with those of its own ``--env-kwargs`` flag, and the evaluation env of ``-optimize`` only
with those of ``--eval-env-kwargs``: pass a recipe's observation options there (Hexacopter-Hover's
``position_error_limit:0.5``), or the env's observation will not fit the model. A recipe's
``policy_kwargs.actor_hidden`` (observation blocks the actor does not see) becomes the zoo's custom-policy entry:
the dotted path of :class:`rwvtol_gym.actor_critic.PrivilegedCriticPolicy` (PPO) or
:class:`~rwvtol_gym.actor_critic.PrivilegedCriticTD3Policy` (TD3) and the blocks' column indices.
A recipe's ``train_episode_steps`` becomes ``max_episode_steps`` in the zoo's ``env_kwargs`` (``gym.make``'s
argument): the zoo's training env truncates there and its evaluation env, made with ``--eval-env-kwargs``, does not;
``enjoy`` makes its env with the config's ``env_kwargs``, so it flies the shorter episodes too.
"""

from __future__ import annotations

import argparse
import difflib
import runpy
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from rwvtol_gym import ENV_IDS
from rwvtol_gym.training import (
    ACTIVATIONS,
    ALGOS,
    PRIVILEGED_CRITIC_POLICIES,
    Curriculum,
    actor_hidden_columns,
    load_hyperparams,
)

ROOT = Path(__file__).resolve().parent.parent
HYPERPARAMS_DIR = ROOT / "agents" / "hyperparams"
ZOO_DIR = HYPERPARAMS_DIR / "zoo"
# Recipe keys with no zoo config counterpart (see the module docstring).
# select_best has none: the zoo keeps its own best_model.zip (by mean return) beside the last model.
# action_smoothness has none: the zoo's TD3 has no CAPS terms (rwvtol_gym.smooth_td3), so it trains plain TD3.
DROPPED = ("eval_freq", "checkpoint_freq", "select_best", "action_smoothness")
# The zoo imports a policy given by its dotted path: each algorithm's asymmetric actor-critic.
PRIVILEGED_CRITIC = {algo: f"rwvtol_gym.actor_critic.{name}" for algo, name in PRIVILEGED_CRITIC_POLICIES.items()}


class InitialStateCurriculum(BaseCallback):
    """The recipes' initial-state curriculum as a zoo ``callback:`` entry.

    Same schedule as :class:`rwvtol_gym.training.Curriculum`, over the run's actual budget (the zoo's ``-n``
    included), which SB3 knows only once training starts. The zoo's training env is a ``DummyVecEnv`` of
    wrapped envs, where a plain ``set_attr`` would land on the outer wrapper, so the scale is set through
    Gymnasium's ``set_wrapper_attr``.

    Args:
        start: Initial-state scale at the first step, in [0, 1].
        until: Fraction of the run's timesteps at which the scale reaches 1, in (0, 1].
        final: Scale of the precision phase, in [0, 1] (``None``: none).
        final_from: Fraction of the run's timesteps at which the precision phase begins.
        final_learning_rate: Constant learning rate of the precision phase (``None``: the run's schedule).
    """

    def __init__(self, start: float, until: float, **precision_phase: float) -> None:
        super().__init__()
        self.curriculum = Curriculum(start=start, until=until, **precision_phase)

    def _on_training_start(self) -> None:
        self._on_rollout_start()

    def _on_rollout_start(self) -> None:
        scale = self.curriculum.apply(self.model, self.num_timesteps, self.model._total_timesteps)
        self.training_env.env_method("set_wrapper_attr", "initial_state_scale", scale)
        self.logger.record("train/initial_state_scale", scale)

    def _on_step(self) -> bool:
        return True


def _python_literal(value: Any) -> str:
    """``value`` as Python source for the zoo's ``eval`` (``True``/``None`` rather than YAML's spellings)."""
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_python_literal(v)}" for k, v in value.items()) + ")"
    return repr(value)


def _flow(value: Any) -> str:
    """``value`` as one line of YAML (flow style)."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).removesuffix("\n...\n").strip()


def to_zoo(hp: dict[str, Any], algo: str, env_id: str | None = None) -> dict[str, Any]:
    """One env's resolved recipe (:func:`~rwvtol_gym.training.load_hyperparams`) in the zoo's format.

    A recipe whose ``policy_kwargs`` name blocks hidden from the actor (``actor_hidden``) becomes the zoo's
    custom-policy form: ``policy`` the dotted path of the algorithm's ``PRIVILEGED_CRITIC`` policy (the zoo
    imports it) and ``actor_hidden`` the blocks' column indices in ``env_id``'s observation.

    Raises:
        ValueError: For an ``activation_fn`` or ``action_noise`` type the zoo cannot express, or an
            ``actor_hidden`` without ``env_id`` or with an algorithm that has no such policy.
    """
    zoo: dict[str, Any] = {}
    if "actor_hidden" in (hp.get("policy_kwargs") or {}):
        if env_id is None:
            raise ValueError("policy_kwargs.actor_hidden needs the env id (its observation layout) to convert")
        if algo not in PRIVILEGED_CRITIC:
            raise ValueError(f"policy_kwargs.actor_hidden needs algo {' or '.join(PRIVILEGED_CRITIC)}, got {algo!r}")
        layout = gym.make(env_id, **(hp.get("env_kwargs") or {})).unwrapped.observation_layout
        hidden = actor_hidden_columns(hp["policy_kwargs"]["actor_hidden"], layout)
        hp = hp | {"policy": PRIVILEGED_CRITIC[algo], "policy_kwargs": hp["policy_kwargs"] | {"actor_hidden": hidden}}
    for key, value in hp.items():
        if key in DROPPED:
            continue
        if key == "normalize":
            # A string the zoo evaluates: the form every zoo version reads (a mapping only since 2.x).
            zoo[key] = _python_literal(value) if isinstance(value, dict) else bool(value)
        elif key == "policy_kwargs":
            kwargs = dict(value)
            parts = []
            for k, v in kwargs.items():
                if k == "activation_fn":
                    if v not in ACTIVATIONS:
                        raise ValueError(f"policy_kwargs.activation_fn must be one of {sorted(ACTIVATIONS)}, got {v!r}")
                    parts.append(f"activation_fn=nn.{ACTIVATIONS[v]}")  # the zoo evaluates with torch's nn in scope
                else:
                    parts.append(f"{k}={_python_literal(v)}")
            zoo[key] = "dict(" + ", ".join(parts) + ")"
        elif key == "learning_rate" and isinstance(value, str):
            # ours: "linear_X"; the zoo splits "<schedule>_<X>" and decays linearly whatever the name.
            zoo[key] = "lin_" + value.removeprefix("linear_")
        elif key == "action_noise":
            if value.get("type") not in ("normal", "ornstein-uhlenbeck"):
                raise ValueError(f"action_noise.type must be 'normal' or 'ornstein-uhlenbeck', got {value!r}")
            zoo["noise_type"] = value["type"]
            zoo["noise_std"] = float(value["sigma"])
        elif key == "curriculum":
            zoo["callback"] = [{"rwvtol_gym.zoo.InitialStateCurriculum": dict(value)}]
        elif key != "train_episode_steps":
            zoo[key] = value
    if hp.get("train_episode_steps") is not None:
        # gym.make's own argument; the zoo makes its evaluation env with --eval-env-kwargs, not env_kwargs
        zoo["env_kwargs"] = dict(zoo.get("env_kwargs") or {}) | {"max_episode_steps": hp["train_episode_steps"]}
    return zoo


def recipe_algo(path: Path) -> str:
    """The SB3 algorithm of a recipe file: its name up to the first dash (``ppo-dr.yml``: ``ppo``)."""
    algo = path.stem.split("-")[0]
    if algo not in ALGOS:
        raise ValueError(f"{path}: the file name must start with one of {list(ALGOS)}")
    return algo


def zoo_yaml(path: Path) -> str:
    """The zoo config text generated from the recipe file ``path``: one entry per registered id."""
    algo = recipe_algo(path)
    table = {env_id: to_zoo(load_hyperparams(path, env_id, algo), algo, env_id) for env_id in ENV_IDS}
    header = (
        f"# Generated from ../{path.name} by `python -m rwvtol_gym.zoo write-hyperparams`: edit that file, not this.\n"
        "# rl-baselines3-zoo format (its strings are evaluated by the zoo itself); eval/checkpoint frequencies are\n"
        "# the zoo's --eval-freq/--save-freq flags.\n"
        f"# python -m rwvtol_gym.zoo train --algo {algo} --env rwvtol/Hexacopter-Hover-v1 \\\n"
        f"#     --conf-file agents/hyperparams/zoo/{path.name}\n"
    )
    lines = [header.rstrip("\n")]
    for env_id, hp in table.items():
        # One key a line, each value in flow style: a diff of the generated files reads like one of the recipes.
        lines.append(f"{env_id}:")
        lines += [f"  {key}: {_flow(value)}" for key, value in hp.items()]
    return "\n".join(lines) + "\n"


def recipe_files(src: Path = HYPERPARAMS_DIR) -> list[Path]:
    """The recipe files of ``src`` (``<algo>[-<variant>].yml``)."""
    return sorted(p for p in Path(src).glob("*.yml") if p.stem.split("-")[0] in ALGOS)


def write_hyperparams(src: Path = HYPERPARAMS_DIR, out: Path = ZOO_DIR, check: bool = False) -> list[Path]:
    """Write (or, with ``check``, compare) the zoo config of every recipe in ``src`` into ``out``.

    Returns:
        The files written, or with ``check`` the files that are missing or differ from the generated text.
    """
    out = Path(out)
    changed = []
    for path in recipe_files(src):
        target = out / path.name
        text = zoo_yaml(path)
        current = target.read_text() if target.is_file() else None
        if current == text:
            continue
        changed.append(target)
        if check:
            diff = difflib.unified_diff((current or "").splitlines(), text.splitlines(), str(target), "generated")
            print("\n".join(diff), file=sys.stderr)
        else:
            out.mkdir(parents=True, exist_ok=True)
            target.write_text(text)
    return changed


def run_zoo_script(script: str, args: list[str]) -> None:
    """Run ``python -m rl_zoo3.<script> ARGS`` with the rwvtol ids registered (``rwvtol_gym`` is imported)."""
    import importlib.util

    module = f"rl_zoo3.{script}"
    if importlib.util.find_spec("rl_zoo3") is None:
        raise SystemExit('rl_zoo3 is not installed: pip install -e ".[zoo]"')
    if importlib.util.find_spec(module) is None:
        raise SystemExit(f"rl_zoo3 has no script {script!r} (e.g. train, enjoy, record_video, record_training)")
    sys.argv = [module, *args]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``write-hyperparams [--check]``, or a zoo script name followed by its arguments."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    if argv[0] == "write-hyperparams":
        parser = argparse.ArgumentParser(prog="python -m rwvtol_gym.zoo write-hyperparams")
        parser.add_argument("--src", type=Path, default=HYPERPARAMS_DIR, help="recipe folder")
        parser.add_argument("--out", type=Path, default=ZOO_DIR, help="zoo config folder")
        parser.add_argument("--check", action="store_true", help="only compare; exit 1 where a file differs")
        ns = parser.parse_args(argv[1:])
        changed = write_hyperparams(ns.src, ns.out, check=ns.check)
        for path in changed:
            print(f"{'differs' if ns.check else 'wrote'}: {path}")
        return 1 if ns.check and changed else 0
    run_zoo_script(argv[0], argv[1:])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

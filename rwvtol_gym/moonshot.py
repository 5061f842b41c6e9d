"""The moonshot figure of the robustness benchmark: where a randomised agent beats the best classical controller.

On each env, the **best classical controller** is the better of the report's controller and its fair rival under
the ``mismatch`` condition (higher success rate, then lower mean RMS position error); the **best randomised
agent** is the best, by the same order, of the agents trained with randomised physical parameters (an agent's
score is the interquartile mean over its training seeds). The agent *wins* the env when, under ``mismatch``, it
beats that controller (higher success rate, or the same rate and a lower RMS error) **and** its nominal RMS error
is at most :data:`NOMINAL_RMS_RATIO` times that controller's nominal RMS error. The figure is the number of
winning envs out of all registered envs: an env without a randomised agent, or one that was not benchmarked,
counts as not won, and the text names it as such.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: The agent's nominal RMS position error may be at most this multiple of the classical controller's.
NOMINAL_RMS_RATIO = 1.2
#: The condition the agents must win and the one that bounds their nominal error.
MISMATCH, NOMINAL = "mismatch", "nominal"


@dataclass(frozen=True)
class EnvVerdict:
    """The moonshot outcome of one env.

    Attributes:
        env_id: The env.
        won: Whether the best randomised agent beats the best classical controller (see the module docstring).
        reason: One line saying why, with the figures compared.
        classical: Label of the best classical controller under ``mismatch`` (``None`` if not benchmarked).
        agent: Label of the best randomised agent (``None`` if the env has none).
    """

    env_id: str
    won: bool
    reason: str
    classical: str | None = None
    agent: str | None = None


def _key(cell: Mapping[str, Any]) -> tuple[float, float]:
    """Ranking key of a cell: success rate first, then the lower mean RMS position error."""
    return (cell["success_rate"], -cell["rms_position_error"])


def verdict(env_id: str, cells: Sequence[Mapping[str, Any]]) -> EnvVerdict:
    """The moonshot outcome on one env from its robustness cells.

    Args:
        env_id: The env.
        cells: Robustness cells (any envs; those of ``env_id`` are used), each a mapping with ``env_id``,
            ``policy``, ``condition``, ``classical`` and ``randomised`` (bools), ``success_rate`` and
            ``rms_position_error`` (mean over episodes; for an agent, the IQM over its training seeds).
    """
    mine = {(c["policy"], c["condition"]): c for c in cells if c["env_id"] == env_id}
    conditions = {condition for _, condition in mine}
    if not mine:
        return EnvVerdict(env_id, False, "not benchmarked")
    if not {MISMATCH, NOMINAL} <= conditions:
        return EnvVerdict(env_id, False, f"not computed: needs the `{NOMINAL}` and `{MISMATCH}` conditions")
    under = {p: c for (p, cond), c in mine.items() if cond == MISMATCH}
    classical = [c for c in under.values() if c["classical"]]
    agents = [c for c in under.values() if c["randomised"]]
    if not classical:
        return EnvVerdict(env_id, False, "no classical controller benchmarked")
    best_c = max(classical, key=_key)
    if not agents:
        return EnvVerdict(env_id, False, "no randomised agent shipped", best_c["policy"])
    best_a = max(agents, key=_key)
    c_nom, a_nom = mine[(best_c["policy"], NOMINAL)], mine[(best_a["policy"], NOMINAL)]
    figures = (
        f"`{MISMATCH}` {best_a['success_rate']:.0%} / {best_a['rms_position_error']:.3g} m against "
        f"{best_c['success_rate']:.0%} / {best_c['rms_position_error']:.3g} m; nominal RMS "
        f"{a_nom['rms_position_error']:.3g} m against {c_nom['rms_position_error']:.3g} m"
    )
    beats = _key(best_a) > _key(best_c)
    close = a_nom["rms_position_error"] <= NOMINAL_RMS_RATIO * c_nom["rms_position_error"]
    if beats and close:
        why = "wins"
    elif beats:
        why = f"beats it under `{MISMATCH}` but its nominal RMS exceeds {NOMINAL_RMS_RATIO}×"
    else:
        why = f"loses under `{MISMATCH}`" + ("" if close else f" and its nominal RMS exceeds {NOMINAL_RMS_RATIO}×")
    return EnvVerdict(
        env_id, beats and close, f"{best_a['policy']} vs {best_c['policy']}: {why} ({figures})", best_c["policy"],
        best_a["policy"],
    )  # fmt: skip


def count(env_ids: Sequence[str], cells: Sequence[Mapping[str, Any]]) -> tuple[int, list[EnvVerdict]]:
    """The number of envs won out of ``env_ids`` (all registered envs) and the verdict of each."""
    verdicts = [verdict(env_id, cells) for env_id in env_ids]
    return sum(v.won for v in verdicts), verdicts


def text(env_ids: Sequence[str], cells: Sequence[Mapping[str, Any]]) -> str:
    """The moonshot paragraph for the README: the count "N of 6" and one line per env."""
    won, verdicts = count(env_ids, cells)
    lines = [
        f"**Moonshot: {won} of {len(env_ids)} envs** — a randomised agent beats the best classical controller "
        f"(report or rival) under `{MISMATCH}` (success rate, then mean RMS position error) while its nominal RMS "
        f"error stays within {NOMINAL_RMS_RATIO}× of that controller's (agents: IQM over training seeds).",
        "",
    ]
    lines += [f"- {v.env_id.removeprefix('rwvtol/')}: {v.reason}" for v in verdicts]
    return "\n".join(lines) + "\n"

"""Time to hover: wall-clock from the start of training to the precision targets, per training seed.

Usage::

    python benchmarks/time_to_hover.py [agents/ppo/rwvtol/Hexacopter-Hover-v1] [--position 0.02] [--attitude 0.02]

Reads each ``seed-<k>/progress.csv`` under the directory: during training, ``rwvtol_gym.training`` logs the
harness's median final position and attitude errors on fixed episodes (8, or the held-out episodes of
``select_best``) every ``eval_freq`` steps (``eval/final_position_error``, ``eval/final_attitude_error``) beside
SB3's ``time/time_elapsed``. The time to hover of a seed is the first logged time at which both medians are within
the targets (the precision targets of the reliable-RL work: 2 cm and 0.02 rad); "never" if no evaluation met them.
It also prints the wall time of the whole run and the throughput, and the median over seeds. This reads logs; it
trains nothing. The figures depend on what else the machine ran at the time, which the logs do not record.
"""

from __future__ import annotations

import argparse
import csv
import re
import statistics
import sys
from pathlib import Path


def time_to_target(
    progress: Path, position: float, attitude: float
) -> tuple[float | None, int | None, float | None, float, int]:
    """Times of one run: first reached, held from, and the run's total seconds and steps.

    Returns:
        ``(first_s, first_steps, held_s, total_s, total_steps)``: the time and step count of the first
        evaluation within both targets, the time from which every later evaluation stays within them (``None``
        where there is none), and the run's wall time and steps.
    """
    with progress.open() as fh:
        rows = list(csv.DictReader(fh))
    first_s = first_steps = held_s = None
    total_s, total_steps = 0.0, 0
    for row in rows:
        if row.get("time/time_elapsed"):
            total_s = float(row["time/time_elapsed"])
            total_steps = int(float(row["time/total_timesteps"]))
        p, a = row.get("eval/final_position_error"), row.get("eval/final_attitude_error")
        if not (p and a):
            continue
        within = float(p) <= position and float(a) <= attitude
        if within and first_s is None:
            first_s, first_steps = total_s, total_steps
        if within and held_s is None:
            held_s = total_s
        elif not within:
            held_s = None
    return first_s, first_steps, held_s, total_s, total_steps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="?", type=Path, default=Path("agents/ppo/rwvtol/Hexacopter-Hover-v1"))
    parser.add_argument("--position", type=float, default=0.02, help="median final position error target (m)")
    parser.add_argument("--attitude", type=float, default=0.02, help="median final attitude error target (rad)")
    args = parser.parse_args(argv)
    seeds = sorted((int(m.group(1)), d) for d in args.runs.glob("seed-*") if (m := re.match(r"seed-(\d+)$", d.name)))
    seeds = [(k, d) for k, d in seeds if (d / "progress.csv").is_file()]
    if not seeds:
        parser.error(f"no seed-<k>/progress.csv under {args.runs}")
    print(
        f"{args.runs}: targets {args.position} m, {args.attitude} rad "
        "(medians over the episodes of each logged evaluation: 8, or select_best's held-out ones)"
    )
    print("| seed | first within target [s] | at step | held from [s] | run wall [s] | run steps | env steps/s |")
    print("|---|---|---|---|---|---|---|")
    firsts, helds = [], []
    for k, run in seeds:
        first, steps, held, total_s, total_n = time_to_target(run / "progress.csv", args.position, args.attitude)
        firsts.append(first)
        helds.append(held)
        rate = total_n / total_s if total_s else float("nan")
        cells = ["never" if x is None else f"{x:.0f}" for x in (first, held)]
        print(f"| {k} | {cells[0]} | {'–' if steps is None else f'{steps:,}'} | {cells[1]} | {total_s:.0f} "
              f"| {total_n:,} | {rate:,.0f} |")  # fmt: skip
    for name, times in (("first within target", firsts), ("held from", helds)):
        median = statistics.median([t if t is not None else float("inf") for t in times])
        reached = sum(t is not None for t in times)
        shown = "never (most seeds did not)" if median == float("inf") else f"{median:.0f} s"
        print(f"{name}: {reached} of {len(times)} seeds; median {shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

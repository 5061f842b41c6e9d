"""Reproduce the report: the open-loop simulations of §3 and the closed loops of §4, as PNG figures.

Usage::

    python -m baselines.report --out results/report

Writes one folder per vehicle with the report's figures (captions say where a run departs from the report:
corrected equations, stable gains) and ``summary.json`` with the key numbers of every run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from baselines.report import helicopter, hexacopter, tiltquad

VEHICLES = {"helicopter": helicopter, "hexacopter": hexacopter, "tiltquad": tiltquad}


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("results/report"), help="output directory")
    p.add_argument("--vehicle", choices=sorted(VEHICLES), action="append", help="only these (default: all)")
    args = p.parse_args(argv)
    summary = {}
    for name in args.vehicle or list(VEHICLES):
        module = VEHICLES[name]
        out = args.out / name
        summary[name] = {"open_loop": module.open_loop(out / "open_loop"), "closed_loop": module.reproduce_report(out)}
        print(f"{name}: figures in {out}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2))
    print(json.dumps(_jsonable(summary), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

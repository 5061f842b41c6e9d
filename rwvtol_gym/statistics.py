"""Across-seed statistics of RL results: interquartile mean and stratified-bootstrap confidence intervals.

One training seed proves nothing (Agarwal et al., "Deep RL at the edge of the statistical precipice",
NeurIPS 2021). The benchmark and robustness tables therefore summarise each (env, algorithm) over its training
seeds with the interquartile mean (IQM: the mean of the middle 50 % of seeds, robust to one outlier seed yet
less noisy than the median) and a 95 % confidence interval from ``rliable``'s stratified bootstrap over seeds,
and they name the worst seed. Each seed's score is itself an aggregate over the same evaluation episodes.

``rliable`` is imported lazily: it comes with the ``train`` extra, like the agents it summarises.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Bootstrap resamples: enough for a stable 95 % interval of 5 seeds, cheap enough for every table cell.
BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95


@dataclass(frozen=True)
class SeedSummary:
    """One metric of one (env, algorithm) across its training seeds.

    Attributes:
        iqm: Interquartile mean over the seeds.
        low: Lower end of the 95 % stratified-bootstrap confidence interval of the IQM.
        high: Upper end of that interval.
        values: The per-seed values, in the order of ``seeds``.
        seeds: The training seeds.
        worst_seed: The seed with the worst value (highest for an error, lowest for a success rate).
    """

    iqm: float
    low: float
    high: float
    values: tuple[float, ...]
    seeds: tuple[int, ...]
    worst_seed: int


def interquartile_mean(values: Sequence[float]) -> float:
    """The mean of the middle 50 % of ``values`` (rliable's IQM; the mean itself for fewer than 4 values).

    Raises:
        ValueError: If ``values`` is empty or not finite.
    """
    from rliable import metrics

    x = _checked(values)
    return float(metrics.aggregate_iqm(x[:, None]))


def summarize(
    values: Sequence[float],
    seeds: Sequence[int],
    higher_is_better: bool,
    reps: int = BOOTSTRAP_REPS,
    random_seed: int = 0,
) -> SeedSummary:
    """IQM and 95 % stratified-bootstrap interval of one metric over training seeds.

    Args:
        values: One value per training seed (e.g. that seed's success rate over the evaluation episodes).
        seeds: The training seeds, same length as ``values``.
        higher_is_better: Whether a larger value is better (success) or worse (an error); picks the worst seed.
        reps: Bootstrap resamples.
        random_seed: Seed of the bootstrap (the intervals are reproducible).

    Raises:
        ValueError: If ``values`` is empty, not finite, or not as long as ``seeds``.
    """
    from rliable import library, metrics

    x = _checked(values)
    if len(seeds) != x.size:
        raise ValueError(f"seeds must name one training seed per value: {len(seeds)} seeds, {x.size} values")
    if x.size == 1:  # every resample of one seed is that seed: skip the (slow) bootstrap, same result
        value = float(x[0])
        return SeedSummary(value, value, value, (value,), (int(seeds[0]),), int(seeds[0]))
    # rliable's layout: (runs, tasks); one task here, the runs are the training seeds.
    # rliable's StratifiedBootstrap draws its resamples from NumPy's global RNG (its random_state argument
    # does not reach them), so seed that for reproducible intervals and restore it: no side effect.
    saved = np.random.get_state()  # noqa: NPY002  (rliable reads the legacy global RNG)
    np.random.seed(random_seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
            point, interval = library.get_interval_estimates(
                {"agent": x[:, None]},
                lambda scores: np.array([metrics.aggregate_iqm(scores)]),
                reps=reps,
                confidence_interval_size=CONFIDENCE,
                random_state=np.random.RandomState(random_seed),
            )
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    worst = int(np.argmin(x) if higher_is_better else np.argmax(x))
    return SeedSummary(
        iqm=float(point["agent"][0]),
        low=float(interval["agent"][0, 0]),
        high=float(interval["agent"][1, 0]),
        values=tuple(float(v) for v in x),
        seeds=tuple(int(s) for s in seeds),
        worst_seed=int(seeds[worst]),
    )


def _checked(values: Sequence[float]) -> np.ndarray:
    x = np.asarray(values, dtype=float).reshape(-1)
    if x.size == 0:
        raise ValueError("values must hold at least one training seed's result")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"values must be finite, got {x.tolist()}")
    return x

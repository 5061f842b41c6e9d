"""Across-seed statistics: the IQM and its bootstrap interval on cases with known answers."""

import numpy as np
import pytest

from rwvtol_gym.statistics import interquartile_mean, summarize

SEEDS = (0, 1, 2, 3, 4)


def test_identical_seeds_give_a_zero_width_interval():
    s = summarize([0.9] * 5, SEEDS, higher_is_better=True)
    assert s.iqm == pytest.approx(0.9) and s.low == pytest.approx(0.9) and s.high == pytest.approx(0.9)


def test_iqm_ignores_one_outlier_seed():
    # 8 values: the IQM is the mean of the middle 4, whatever the outliers are.
    values = [100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -100.0]
    assert interquartile_mean(values) == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))


def test_interval_brackets_the_iqm_and_names_the_worst_seed():
    success = [1.0, 1.0, 0.95, 0.05, 1.0]
    s = summarize(success, SEEDS, higher_is_better=True)
    assert s.low <= s.iqm <= s.high and s.high - s.low > 0.1
    assert s.worst_seed == 3 and s.values == tuple(success)
    errors = summarize([0.04, 0.08, 0.05, 0.09, 0.11], (10, 11, 12, 13, 14), higher_is_better=False)
    assert errors.worst_seed == 14


def test_interval_is_reproducible():
    values = [0.1, 0.3, 0.2, 0.5, 0.4]
    assert summarize(values, SEEDS, False) == summarize(values, SEEDS, False)


@pytest.mark.parametrize(
    ("values", "seeds", "match"),
    [([], (), "at least one"), ([1.0, np.nan], (0, 1), "finite"), ([1.0, 2.0], (0,), "one training seed")],
)
def test_bad_input_is_named(values, seeds, match):
    with pytest.raises(ValueError, match=match):
        summarize(values, seeds, True)


def test_global_numpy_rng_is_left_untouched():
    np.random.seed(123)  # noqa: NPY002
    expected = np.random.random()  # noqa: NPY002
    np.random.seed(123)  # noqa: NPY002
    summarize([0.1, 0.3, 0.2, 0.5, 0.4], SEEDS, False)
    assert np.random.random() == expected  # noqa: NPY002

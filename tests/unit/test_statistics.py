"""crushsim.analysis.statistics on synthetic data of known distribution: the bootstrap interval
covers the true mean about 95 % of the time, a zero effect is called resolved at most about 5 %
of the time, a real one is found, and the pieces agree with their formulas."""

import math

import numpy as np
import pytest

from crushsim.analysis.statistics import (RESAMPLES, confidence_interval, describe, mean_band,
                                          paired_effect, samples_for_target, sign_flip_p,
                                          t_interval)


def test_the_interval_covers_the_true_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(11)
    trials, n = 200, 20
    hits = 0
    for k in range(trials):
        low, high = confidence_interval(rng.normal(10.0, 2.0, n), seed=k)
        hits += low <= 10.0 <= high
    assert 0.88 <= hits / trials <= 0.99  # binomial sd at 95 %: 1.5 %


def test_the_t_interval_of_a_few_timings():
    # 1, 2, 3: mean 2, sd 1, t(0.975, 2 degrees of freedom) = 4.3027
    low, high = t_interval([1.0, 2.0, 3.0])
    assert low == pytest.approx(2.0 - 4.302653 / math.sqrt(3)) and high == pytest.approx(
        2.0 + 4.302653 / math.sqrt(3))
    assert all(math.isnan(x) for x in t_interval([1.5]))
    # on normal data it covers the true mean 95 % of the time, five values an interval
    rng = np.random.default_rng(5)
    hits = sum(lo <= 1.8 <= hi for lo, hi in
               (t_interval(rng.normal(1.8, 0.2, 5)) for _ in range(2000)))
    assert 0.935 <= hits / 2000 <= 0.965  # binomial sd 0.5 %


def test_a_zero_effect_is_rarely_resolved_and_a_real_one_is_found():
    rng = np.random.default_rng(12)
    trials, n = 300, 8
    false = found = 0
    for k in range(trials):
        unbreakable = rng.normal(5.0, 1.0, n)  # the samples differ a lot ...
        noise = rng.normal(0.0, 0.3, n)  # ... the twins of one sample much less
        false += paired_effect(unbreakable + noise, unbreakable, seed=k)["resolved"]
        found += paired_effect(unbreakable + noise - 0.5, unbreakable, seed=k)["resolved"]
    assert false / trials <= 0.08  # about 5 %: the sign-flip test is exact
    assert found / trials >= 0.8  # half the samples' spread: the pairing finds it


def test_the_sign_flip_test_is_exact_for_small_ensembles():
    assert sign_flip_p(np.arange(1.0, 9.0)) == pytest.approx(2 / 256)  # all 8 signs agree
    assert sign_flip_p([1.0, -1.0, 2.0, -2.0]) == 1.0
    assert sign_flip_p(np.zeros(5)) == 1.0
    assert sign_flip_p([3.0]) == 1.0 and math.isnan(sign_flip_p([]))


def test_describe_and_the_samples_for_a_five_percent_interval():
    values = np.array([9.0, 10.0, 11.0, 10.0, np.nan])
    d = describe(values)
    assert d["n"] == 4 and d["mean"] == 10.0 and d["resamples"] == RESAMPLES
    assert d["sd"] == pytest.approx(np.std([9, 10, 11, 10], ddof=1))
    assert d["ci_low"] < 10.0 < d["ci_high"]
    assert d["samples_for_5pct"] == math.ceil((1.96 * d["sd"] / 0.5) ** 2)
    assert samples_for_target([3.0, 3.0]) == 2
    assert math.isnan(describe([1.0])["ci_low"])
    assert describe([2.0, 2.0, 2.0])["ci_low"] == 2.0


def test_a_paired_effect_uses_the_pairs_where_both_twins_have_the_figure():
    crushable = np.array([2.0, 3.0, np.nan, 4.0])
    unbreakable = np.array([1.0, 1.0, 1.0, np.nan])
    e = paired_effect(crushable, unbreakable)
    assert e["n"] == 2 and e["mean"] == 1.5 and e["relative"] == 1.5
    assert not e["resolved"]  # two pairs cannot give p < 0.05 (p >= 2/4)


def test_the_mean_band_of_known_curves():
    x = np.linspace(0.0, 1.0, 11)
    curves = [(x, 2.0 * x), (x, 2.0 * x + 0.2), (x[:6], 2.0 * x[:6] + 0.1)]
    band = mean_band(np.array([0.25, 0.5, 0.75]), curves)
    assert band["mean"][0] == pytest.approx(0.6) and band["mean"][1] == pytest.approx(1.1)
    assert math.isnan(band["mean"][2])  # the third member does not reach 0.75
    half = 4.302653 * 0.1 / math.sqrt(3)  # t(0.975, 2) sd / sqrt(n)
    assert band["high"][0] - band["mean"][0] == pytest.approx(half, rel=1e-5)


def test_an_effect_is_relative_only_to_an_unbreakable_figure_of_one_sign():
    from crushsim.analysis.statistics import paired_effect

    e = paired_effect([-0.05, -0.02, -0.04], [-0.01, 0.02, 0.0])  # a gap that crosses zero
    assert e["mean"] == pytest.approx(-0.04) and math.isnan(e["relative"])
    assert all(math.isnan(x) for x in e["relative_ci"])
    e = paired_effect([-3.0, -4.0], [-1.0, -3.0])  # negative throughout: a magnitude of 2
    assert e["relative"] == pytest.approx(-1.5 / 2.0)


def test_two_groups_of_different_samples_are_compared_unpaired():
    from crushsim.analysis.statistics import unpaired_difference

    rng = np.random.default_rng(3)
    calls = 0
    for k in range(40):  # the same distribution: the difference is rarely resolved
        a, b = rng.normal(10.0, 1.0, 8), rng.normal(10.0, 1.0, 8)
        calls += unpaired_difference(a, b, seed=k)["resolved"]
    assert calls <= 5
    a, b = rng.normal(10.0, 1.0, 8), rng.normal(13.0, 1.0, 8)
    out = unpaired_difference(a, b)
    assert out["resolved"] and 1.0 < out["ci_low"] < out["mean"] < out["ci_high"] < 5.0
    assert out["mean"] == pytest.approx(b.mean() - a.mean())
    assert out["relative"] == pytest.approx(out["mean"] / a.mean())
    assert out["p_permutation"] < 0.01
    # the groups need not be the same size, and NaN members are left out
    c = unpaired_difference([1.0, 2.0, math.nan, 3.0], [2.0, 3.0, 4.0, 5.0, 6.0])
    assert (c["n_first"], c["n_second"]) == (3, 5) and c["mean"] == pytest.approx(2.0)
    # a figure of both signs has no relative size
    assert math.isnan(unpaired_difference([-1.0, 1.0, 0.5], [0.0, 2.0, 1.0])["relative"])

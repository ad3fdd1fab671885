"""Statistics of an ensemble of samples: the spread of a figure, and the crushing effect as a
paired difference (pure numpy and scipy; tests/unit/test_statistics.py checks them on synthetic
data of known distribution).

A granular sample is chaotic: two samples of one study differ by as much as the effect of
crushing. So a figure is quoted as the mean over independent samples with a 95 % confidence
interval, and the effect of crushing as the mean of the paired differences crushable minus
unbreakable on the same sample (the pairing removes the sample-to-sample spread they share).

- The confidence interval is a bootstrap over the samples (``scipy.stats.bootstrap``, BCa,
  ``RESAMPLES`` resamples, stated in every result; the percentile interval where BCa cannot be
  formed, e.g. all differences equal).
- The paired test is the sign-flip permutation test of the mean difference, two-sided: every
  one of the 2^n sign patterns for n <= ``EXACT_UP_TO``, RESAMPLES random ones beyond.
- An effect is *resolved* when its CI excludes zero and the test rejects zero at 5 %. The
  bootstrap CI alone is narrow for a handful of samples: on normal data it covered the true
  mean in 89.8 % of 1000 ensembles of 8, 93.2 % of 16 and 94.0 % of 30; with the exact test,
  3.8 %, 5.3 % and 5.0 % of zero effects were called resolved
  (``docs/scripts/statistics_calibration.py``).
- A handful of repeated timings (the bench's rounds) gets Student's t interval
  (``t_interval``): on normal data it covered the mean in 95.9 % of 2,000 sets of five, where
  the bootstrap's covered it in 89.8 % of ensembles of 8 (above).
- Two groups of different samples (two ways of preparing them) are compared by
  ``unpaired_difference``: each group resampled on its own, and the permutation test of the
  group labels.
- The samples that would shrink the CI's half-width to ``TARGET`` (5 %) of the mean follow from
  the observed spread, n = (1.96 s / (0.05 |mean|))^2, rounded up.
"""

import math
import warnings

import numpy as np
from scipy import stats

RESAMPLES = 9999
LEVEL = 0.95
ALPHA = 0.05
TARGET = 0.05  # relative half-width the sample count is sized for
EXACT_UP_TO = 12  # all 2^n sign patterns up to this many pairs (4096), RESAMPLES drawn beyond


def _finite(values) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def confidence_interval(values, seed: int = 0) -> tuple[float, float]:
    """The bootstrap 95 % CI of the mean of ``values`` (NaN, NaN for fewer than two)."""
    a = _finite(values)
    if len(a) < 2:
        return math.nan, math.nan
    if np.all(a == a[0]):
        return float(a[0]), float(a[0])
    for method in ("BCa", "percentile"):
        with np.errstate(all="ignore"):
            res = stats.bootstrap((a,), np.mean, n_resamples=RESAMPLES, confidence_level=LEVEL,
                                  method=method, random_state=np.random.default_rng(seed))
        low, high = res.confidence_interval
        if math.isfinite(low) and math.isfinite(high):
            return float(low), float(high)
    return math.nan, math.nan


def t_interval(values) -> tuple[float, float]:
    """The 95 % CI of the mean of ``values`` by Student's t (NaN, NaN for fewer than two): for
    a handful of repeated timings, fewer than the bootstrap's interval covers well."""
    a = _finite(values)
    if len(a) < 2:
        return math.nan, math.nan
    half = stats.t.ppf(0.5 + LEVEL / 2, len(a) - 1) * a.std(ddof=1) / math.sqrt(len(a))
    return float(a.mean() - half), float(a.mean() + half)


def samples_for_target(values) -> float:
    """Samples needed for a CI half-width of TARGET of the mean, from the observed spread."""
    a = _finite(values)
    if len(a) < 2 or a.mean() == 0.0:
        return math.nan
    sd = a.std(ddof=1)
    return float(max(2, math.ceil((1.96 * sd / (TARGET * abs(a.mean()))) ** 2)))


def describe(values, seed: int = 0) -> dict:
    """Mean, standard deviation, 95 % CI, member count, and the samples for a 5 % CI."""
    a = _finite(values)
    low, high = confidence_interval(a, seed)
    return {"n": int(len(a)), "mean": float(a.mean()) if len(a) else math.nan,
            "sd": float(a.std(ddof=1)) if len(a) > 1 else math.nan,
            "ci_low": low, "ci_high": high, "resamples": RESAMPLES,
            "samples_for_5pct": samples_for_target(a)}


def sign_flip_p(differences, seed: int = 0) -> float:
    """Two-sided p-value of the sign-flip permutation test that the mean difference is zero."""
    d = _finite(differences)
    if len(d) == 0:
        return math.nan
    if len(d) == 1 or np.all(d == 0.0):  # one pair: both signs give the same |mean|
        return 1.0
    n_patterns = 2 ** len(d)
    res = stats.permutation_test(
        (d,), np.mean, permutation_type="samples", alternative="two-sided",
        n_resamples=n_patterns if len(d) <= EXACT_UP_TO else RESAMPLES,
        random_state=np.random.default_rng(seed))
    return float(res.pvalue)


def paired_effect(crushable, unbreakable, seed: int = 0) -> dict:
    """The crushing effect: crushable minus unbreakable on the same samples (pairs where both
    are finite), its mean, relative size (to the unbreakable mean, where every unbreakable value
    has one sign), CI, test and verdict."""
    a, b = np.asarray(crushable, dtype=float), np.asarray(unbreakable, dtype=float)
    both = np.isfinite(a) & np.isfinite(b)
    d = a[both] - b[both]
    out = describe(d, seed)
    # relative to the unbreakable mean only where that is a magnitude: one sign on every sample
    one_sign = both.any() and (np.all(b[both] > 0) or np.all(b[both] < 0))
    base = abs(float(b[both].mean())) if one_sign else math.nan
    out["relative"] = out["mean"] / base if one_sign else math.nan
    out["relative_ci"] = ([out["ci_low"] / base, out["ci_high"] / base] if one_sign
                          else [math.nan, math.nan])
    out["p_sign_flip"] = sign_flip_p(d, seed)
    excludes_zero = out["ci_low"] > 0.0 or out["ci_high"] < 0.0
    out["resolved"] = bool(excludes_zero and out["p_sign_flip"] < ALPHA)
    out["samples_for_5pct"] = samples_for_target(d)
    return out


def unpaired_difference(first, second, seed: int = 0) -> dict:
    """``second`` minus ``first`` where the two are different samples (two preparations, two
    ensembles): the difference of the means, its relative size (to the first mean, where every
    first value has one sign), a bootstrap 95 % CI resampling each group on its own (BCa, the
    percentile interval where BCa cannot be formed), the two-sided permutation test of equal
    means (group labels shuffled) and the verdict, resolved as ``paired_effect`` says it."""
    a, b = _finite(first), _finite(second)
    out = {"n_first": int(len(a)), "n_second": int(len(b)), "resamples": RESAMPLES,
           "mean": float(b.mean() - a.mean()) if len(a) and len(b) else math.nan,
           "ci_low": math.nan, "ci_high": math.nan, "p_permutation": math.nan}
    if len(a) >= 2 and len(b) >= 2:
        def difference(x, y, axis=-1):
            return np.mean(y, axis=axis) - np.mean(x, axis=axis)
        for method in ("BCa", "percentile"):
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = stats.bootstrap((a, b), difference, n_resamples=RESAMPLES,
                                      confidence_level=LEVEL, method=method,
                                      random_state=np.random.default_rng(seed))
            low, high = res.confidence_interval
            if math.isfinite(low) and math.isfinite(high):
                out["ci_low"], out["ci_high"] = float(low), float(high)
                break
        out["p_permutation"] = float(stats.permutation_test(
            (a, b), difference, permutation_type="independent", alternative="two-sided",
            n_resamples=RESAMPLES, random_state=np.random.default_rng(seed)).pvalue)
    one_sign = len(a) > 0 and (np.all(a > 0) or np.all(a < 0))
    base = abs(float(a.mean())) if one_sign else math.nan
    out["relative"] = out["mean"] / base if one_sign else math.nan
    out["relative_ci"] = ([out["ci_low"] / base, out["ci_high"] / base] if one_sign
                          else [math.nan, math.nan])
    excludes_zero = out["ci_low"] > 0.0 or out["ci_high"] < 0.0
    out["resolved"] = bool(excludes_zero and out["p_permutation"] < ALPHA)
    return out


def mean_band(x_grid: np.ndarray, curves: list[tuple[np.ndarray, np.ndarray]]) -> dict:
    """The members' curves (x, y) interpolated onto ``x_grid``, their mean and its pointwise
    95 % interval (Student's t over the members), where every member with a curve reaches (NaN
    elsewhere: a mean over the members that went furthest would be a mean of another sample)."""
    ys = np.full((len(curves), len(x_grid)), np.nan)
    for k, (x, y) in enumerate(curves):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if len(x) < 2:
            continue
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        inside = (x_grid >= x[0]) & (x_grid <= x[-1])
        ys[k, inside] = np.interp(x_grid[inside], x, y)
    n = np.sum(np.isfinite(ys), axis=0)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # columns no member reaches
        mean = np.nanmean(ys, axis=0)
        sd = np.nanstd(ys, axis=0, ddof=1)
        half = stats.t.ppf(0.5 + LEVEL / 2, np.maximum(n - 1, 1)) * sd / np.sqrt(n)
    every = max(sum(len(x) >= 2 for x, _ in curves), 1)
    mean = np.where(n == every, mean, np.nan)
    half = np.where((n == every) & (n >= 2), half, np.nan)
    return {"x": x_grid, "mean": mean, "low": mean - half, "high": mean + half, "n": n}


def _number(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.4g}"


def effects_table(figures: dict) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of an ensemble's figures, as ``crushsim ensemble`` summarises them
    (figure name -> {"crushable", "unbreakable": describe(), "effect": paired_effect()}), for
    ensemble.md and the report alike."""
    header = ["figure", "crushable mean [95 % CI]", "unbreakable mean [95 % CI]",
              "effect [95 % CI]", "relative", "p", "verdict", "n for 5 %"]
    rows = []
    for name, f in figures.items():
        c, u, e = f["crushable"], f["unbreakable"], f["effect"]
        finite = e["mean"] is not None and math.isfinite(e["mean"])
        relative = e.get("relative")
        rel = (f"{100 * relative:+.1f} %" if relative is not None and math.isfinite(relative)
               else "-")
        verdict = ("resolved" if e["resolved"] else "not resolved") if finite else "crushable only"
        rows.append([name, *(f"{_number(d['mean'])} [{_number(d['ci_low'])}, "
                             f"{_number(d['ci_high'])}]" for d in (c, u, e)),
                     rel, _number(e["p_sign_flip"]), verdict,
                     " / ".join(_number(d["samples_for_5pct"]) for d in (c, u, e))])
    return header, rows

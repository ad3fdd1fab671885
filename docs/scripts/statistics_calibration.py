"""How often the ensemble statistics are right, on synthetic data of known distribution.

For ensembles of n = 8, 16 and 30 samples: how often the bootstrap 95 % interval of the mean
covers the true mean (normal data, mean 10, sd 2), and how often a zero crushing effect is
called resolved (twins whose paired differences are pure noise). Run from the repository:

    .venv/bin/python docs/scripts/statistics_calibration.py [TRIALS]

(docs/ensembles.md quotes its output for 1000 trials; tests/studies/test_ensemble.py checks
the same rates with bounds.)
"""

import sys

import numpy as np

from crushsim.analysis.statistics import confidence_interval, paired_effect


def calibration(n: int, trials: int, seed: int = 1) -> tuple[float, float]:
    """(coverage of the true mean, rate of zero effects called resolved)."""
    rng = np.random.default_rng([seed, n])
    hits = sum(lo <= 10.0 <= hi for lo, hi in (
        confidence_interval(rng.normal(10.0, 2.0, n), seed=k) for k in range(trials)))
    false = 0
    for k in range(trials):
        unbreakable = rng.normal(5.0, 1.0, n)
        false += paired_effect(unbreakable + rng.normal(0.0, 0.5, n), unbreakable,
                               seed=k)["resolved"]
    return hits / trials, false / trials


if __name__ == "__main__":
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    print(f"{trials} synthetic ensembles per row")
    print("samples  coverage of the 95 % CI  zero effects called resolved")
    for n in (8, 16, 30):
        coverage, false = calibration(n, trials)
        print(f"{n:7d}  {coverage:23.3f}  {false:28.3f}")

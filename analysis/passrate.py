"""Pass rates with their uncertainty: the Wilson score interval of a binomial proportion.

A pass rate over 20 drawn robots is an estimate of the fraction of robots that pass; its 95 % Wilson
interval (scipy.stats.binomtest) says how far that fraction may lie from it. Two variants whose
intervals overlap are not told apart by the draw, whatever order their rates put them in.
"""
from __future__ import annotations

CONFIDENCE = 0.95


def wilson_interval(passed: int, episodes: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """(low, high), fractions in [0, 1], of the Wilson score interval of ``passed`` of ``episodes``;
    (0, 1) for no episodes, which estimate nothing."""
    from scipy.stats import binomtest  # scipy.stats takes a second to import: only when a rate is asked for

    if episodes <= 0:
        return 0.0, 1.0
    if not 0 <= passed <= episodes:
        raise ValueError(f"passed must be in [0, {episodes}], got {passed}")
    ci = binomtest(int(passed), int(episodes)).proportion_ci(confidence_level=confidence, method="wilson")
    # The closed ends are exact (0 and 1); round off the float noise so the printed figures are stable.
    return round(float(ci.low), 6), round(float(ci.high), 6)


def overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """True when the two intervals (low, high) share a point."""
    return a[0] <= b[1] and b[0] <= a[1]


def percent_range(interval: tuple[float, float]) -> str:
    """An interval as whole percent, each end rounded to the nearest, e.g. ``76-99 %`` for 19 of 20."""
    lo, hi = interval
    return f"{round(100 * lo):d}-{round(100 * hi):d} %"

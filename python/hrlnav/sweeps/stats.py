"""Spread over seeds: mean, sample standard deviation and the 95 % Student-t interval of
the mean, for the handful of seeds a sweep trains (the t quantile, not 1.96, is what
keeps 3 seeds honest: 4.30 standard errors, not 1.96)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence


def t_cdf_two_sided(t: float, dof: int) -> float:
    """P(|T| <= t) for Student's t with ``dof`` (integer >= 1) degrees of freedom, by the
    finite series in cos(theta), theta = atan(t / sqrt(dof)) (Abramowitz and Stegun
    26.7.3-4): exact for integer ``dof``, with no special functions."""
    if dof < 1:
        raise ValueError(f"degrees of freedom must be >= 1, got {dof}")
    if t <= 0:
        return 0.0
    theta = math.atan(t / math.sqrt(dof))
    c2 = math.cos(theta) ** 2
    if dof % 2 == 1:
        term, series = math.cos(theta), 0.0
        if dof > 1:
            series = term
            for k in range(1, (dof - 3) // 2 + 1):
                term *= c2 * (2 * k) / (2 * k + 1)
                series += term
        return 2 / math.pi * (theta + math.sin(theta) * series)
    term, series = 1.0, 1.0
    for k in range(1, (dof - 2) // 2 + 1):
        term *= c2 * (2 * k - 1) / (2 * k)
        series += term
    return math.sin(theta) * series


def t_quantile(p: float, dof: int) -> float:
    """The ``p`` quantile (``p`` in (0.5, 1)) of Student's t with ``dof`` degrees of
    freedom, by bisection on ``t_cdf_two_sided`` (to 1e-12)."""
    if not 0.5 < p < 1:
        raise ValueError(f"p must be in (0.5, 1), got {p}")
    mass = 2 * p - 1
    low, high = 0.0, 1.0
    while t_cdf_two_sided(high, dof) < mass:
        high *= 2
    while high - low > 1e-12 * max(1.0, high):
        mid = (low + high) / 2
        low, high = (mid, high) if t_cdf_two_sided(mid, dof) < mass else (low, mid)
    return (low + high) / 2


@dataclasses.dataclass(frozen=True)
class Spread:
    """A metric over ``n`` seeds: its mean, sample standard deviation (``n - 1``) and the
    95 % t-interval of the mean; ``std`` and ``ci95`` are None for fewer than two seeds,
    and every field is None for none."""

    n: int
    mean: float | None
    std: float | None
    ci95: tuple[float, float] | None


def spread(values: Sequence[float], within: tuple[float, float] | None = None) -> Spread:
    """The spread of ``values`` (one per seed); the interval cut to ``within`` when given
    (a rate's mean lies in [0, 1], and 3 seeds' t-interval easily reaches past it)."""
    n = len(values)
    if n == 0:
        return Spread(0, None, None, None)
    mean = math.fsum(values) / n
    if n == 1:
        return Spread(1, mean, None, None)
    std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1))
    half = t_quantile(0.975, n - 1) * std / math.sqrt(n)
    low, high = mean - half, mean + half
    if within is not None:
        low, high = max(low, within[0]), min(high, within[1])
    return Spread(n, mean, std, (low, high))

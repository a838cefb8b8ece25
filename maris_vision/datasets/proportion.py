"""A success rate with its 95 % Wilson score interval: how sure a figure over k of n frames (or scenes) is."""

from __future__ import annotations

import math

import msgspec
from scipy.stats import binomtest

CONFIDENCE = 0.95


class Proportion(msgspec.Struct, frozen=True):
    """k successes of n trials, the rate k / n and its Wilson interval (nan where n is 0)."""

    k: int
    n: int
    value: float
    low: float
    high: float

    @classmethod
    def of(cls, k: int, n: int) -> Proportion:
        """The rate k / n with its 95 % Wilson score interval (scipy's binomtest)."""
        if not 0 <= k <= n:
            raise ValueError(f"a proportion needs 0 <= k <= n, got k={k}, n={n}")
        if n == 0:
            return cls(0, 0, math.nan, math.nan, math.nan)
        ci = binomtest(k, n).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
        return cls(k, n, k / n, float(ci.low), float(ci.high))

    def text(self, percent: bool = True) -> str:
        """'93.2 % [91.0, 95.0]' (or the rate as a fraction); a dash when nothing was counted."""
        if self.n == 0:
            return "-"
        if percent:
            return f"{100 * self.value:.1f} % [{100 * self.low:.1f}, {100 * self.high:.1f}]"
        return f"{self.value:.3f} [{self.low:.3f}, {self.high:.3f}]"

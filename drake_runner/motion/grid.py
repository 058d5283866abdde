"""The time grid on which path constraints and integral costs are evaluated.

It contains every breakpoint (knots, phase boundaries, event instants) and ``points_per_interval``
evenly spaced points strictly between consecutive breakpoints (walking paper §6: constraints at the
knots and between them), its *base samples*. Integrals use the trapezoidal rule on the base samples.
It may also hold *output samples* (``with_output_times``): the times a solution is sampled at, where
only the constraint families a case names hold; they carry no quadrature weight, so the integral
costs stay those of the base samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_runner.errors import InputError


def output_times(duration_s: float, rate_hz: float) -> np.ndarray:
    """The times at which a solution is sampled: uniform over [0, duration] at ≥ ``rate_hz``."""
    return np.linspace(0.0, duration_s, int(math.ceil(duration_s * rate_hz)) + 1)


@dataclass(frozen=True)
class TimeGrid:
    times_s: np.ndarray     # (num_samples,), increasing, first 0 and last T
    weights_s: np.ndarray   # (num_samples,), trapezoidal quadrature weights over the base samples, sum = T
    is_output: np.ndarray | None = None   # (num_samples,) bool: an output sample (weight 0); None: none

    @staticmethod
    def from_breakpoints(breakpoints_s, points_per_interval: int) -> "TimeGrid":
        if points_per_interval < 0:
            raise InputError(f"points_per_interval = {points_per_interval}: must be >= 0")
        b = np.unique(np.round(np.asarray(breakpoints_s, dtype=float), 12))
        times = [b[0]]
        for t0, t1 in zip(b[:-1], b[1:]):
            times.extend(np.linspace(t0, t1, points_per_interval + 2)[1:])
        return TimeGrid.from_times(times)

    @staticmethod
    def from_times(times_s) -> "TimeGrid":
        """The grid of exactly these (increasing) sample times, with trapezoid weights."""
        times = np.asarray(times_s, dtype=float)
        if np.any(np.diff(times) <= 0):
            raise InputError("grid times must be strictly increasing")
        dt = np.diff(times)
        weights = np.zeros_like(times)
        weights[:-1] += dt / 2
        weights[1:] += dt / 2
        return TimeGrid(times, weights)

    def with_times(self, extra_times_s) -> "TimeGrid":
        """This grid with further base samples inserted (e.g. just before a strike)."""
        if self.is_output is not None:
            raise ValueError("base samples go in before the output samples")
        return TimeGrid.from_times(np.sort(np.r_[self.times_s, np.asarray(extra_times_s, float)]))

    def with_output_times(self, rate_hz: float, keep=None, tol_s: float = 1e-9) -> "TimeGrid":
        """This grid with, as output samples, every time t of ``output_times`` over its span that
        it does not already hold (within ``tol_s``) and, if given, with ``keep(t)`` true; the base
        samples keep their weights."""
        extra = output_times(float(self.times_s[-1]), rate_hz)
        extra = extra[np.abs(extra[:, None] - self.times_s[None, :]).min(axis=1) > tol_s]
        if keep is not None:
            extra = extra[[bool(keep(t)) for t in extra]]
        times = np.r_[self.times_s, extra]
        order = np.argsort(times, kind="stable")
        is_output = np.r_[self.output_mask, np.ones(len(extra), bool)][order]
        weights = np.r_[self.weights_s, np.zeros(len(extra))][order]
        return TimeGrid(times[order], weights, is_output)

    @property
    def output_mask(self) -> np.ndarray:
        """(num_samples,) bool: True at the output samples."""
        return np.zeros(self.num_samples, bool) if self.is_output is None else self.is_output

    @property
    def base_samples(self) -> np.ndarray:
        """Indices of the base samples (knots, phase boundaries, points between), increasing."""
        return np.flatnonzero(~self.output_mask)

    @property
    def output_samples(self) -> np.ndarray:
        """Indices of the output samples, increasing (empty without ``with_output_times``)."""
        return np.flatnonzero(self.output_mask)

    @property
    def num_samples(self) -> int:
        return len(self.times_s)

    def indices_in(self, t_start_s: float, t_end_s: float, *, include_start=True,
                   include_end=True, tol=1e-9) -> np.ndarray:
        """Sample indices with t in [t_start, t_end] (ends optionally excluded)."""
        t = self.times_s
        lo = t >= t_start_s - tol if include_start else t > t_start_s + tol
        hi = t <= t_end_s + tol if include_end else t < t_end_s - tol
        return np.flatnonzero(lo & hi)

    def index_of(self, t_s: float, tol=1e-9) -> int:
        hits = np.flatnonzero(np.abs(self.times_s - t_s) <= tol)
        if not len(hits):
            raise ValueError(f"t = {t_s} s is not a grid sample")
        return int(hits[0])

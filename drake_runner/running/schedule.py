"""The contact schedule of one running step, for any stance side, start time and footprint: the
rows of the contact and clearance constraints, the ZMP regions, the support and flight samples and
the body carrying the ground reaction at each sample. The symmetric step uses one schedule; the
stride formulation two (right step, then left step).

Within a step of duration T from the stance foot's strike at t₀ (local time τ = t − t₀): support
[0, t_s] split evenly into foot strike [0, t₁] (rear foot flat), mid-support [t₁, t₂] (whole
foot flat) and toe-off [t₂, t_s] (hinging about the ball line); flight [t_s, T]. The swing foot
clears the ground until it strikes at τ = T (the next step's business).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drake_runner.constraints.selection import Row
from drake_runner.dynamics.whole_body import SampleLayout
from drake_runner.gait.contact import band_rows, held_rows, unheld_clear_rows
from drake_runner.gait.footprint import Footprint
from drake_runner.gait.running_timing import RunningTiming

TOL_S = 1e-9
STRIKE_GAP_S = 1e-5    # the swing foot clears the ground until this close to its strike
OTHER = {"r": "l", "l": "r"}


def support_body_at(timing: RunningTiming, tau_s: float, side: str = "r") -> str | None:
    """The body carrying the ground reaction at local time τ of a step on foot ``side``: its rear
    foot up to the end of mid-support, its fore foot in toe-off, none from toe-off on (flight)."""
    _, t2, toe_off, _ = timing.phase_boundaries_s()
    if tau_s < t2 - TOL_S:
        return f"{side}_rearfoot"
    return f"{side}_forefoot" if tau_s < toe_off - TOL_S else None


def _mode(timing: RunningTiming, tau: float) -> str | None:
    """The stance foot's contact mode at local time τ (None: flight); at t₂ the flat foot already
    implies the hinge, so the boundary sample keeps the flat mode (no duplicate rows)."""
    t1, t2, t_s, _ = timing.phase_boundaries_s()
    if tau > t_s + TOL_S:
        return None
    if tau <= t2 + TOL_S:
        return "flat_with_toes" if tau >= t1 - TOL_S else "flat"
    return "ball_hinge"


@dataclass
class StepSchedule:
    """Rows and sample sets of one or more steps, keyed by grid sample (merged step by step)."""

    contact_rows: dict[int, list[Row]] = field(default_factory=dict)
    clearance_rows: dict[int, list[Row]] = field(default_factory=dict)
    polygons: dict[int, np.ndarray] = field(default_factory=dict)
    support_samples: list[int] = field(default_factory=list)
    flight_tolerance_bw: dict[int, float] = field(default_factory=dict)
    support_bodies: dict[int, str | None] = field(default_factory=dict)

    def add_step(self, layout: SampleLayout, timing: RunningTiming, times_s: np.ndarray, knot_samples: set[int],
                 t0_s: float, stance: Footprint, settings, strike_sample: int, include_end: bool) -> None:
        """The step on foot ``stance.side`` from t₀ to t₀ + T: samples with t₀ ≤ t < t₀ + T, and
        t₀ + T itself when ``include_end`` (the last step of the problem; its end state is tied
        to the start by symmetry or periodicity, so the swing foot's strike gets no rows there)."""
        t1, t2, t_s, T = timing.phase_boundaries_s()
        side = stance.side
        regions = {"flat": stance.region("strike"), "flat_with_toes": stance.region("mid"),
                   "ball_hinge": stance.region("toe_off")}
        for k, t in enumerate(times_s):
            tau = t - t0_s
            if tau < -TOL_S or tau > T + TOL_S or (tau > T - TOL_S and not include_end):
                continue
            mode = _mode(timing, tau)
            clearance = self.clearance_rows.setdefault(k, [])
            if mode is not None:
                if k in knot_samples:
                    no_slip = settings.no_slip == "all" or k == strike_sample
                    self.contact_rows.setdefault(k, []).extend(held_rows(layout, stance, mode, no_slip))
                else:
                    clearance += band_rows(layout, stance, mode, settings.contact_sag_m, horizontal=False)
                clearance += unheld_clear_rows(layout, side, mode, settings.clearance_m)
            else:
                clearance += unheld_clear_rows(layout, side, None, settings.clearance_m)
            if tau < T - STRIKE_GAP_S:   # the swing foot strikes at T
                clearance += unheld_clear_rows(layout, OTHER[side], None, settings.clearance_m)
            if tau < t_s - TOL_S:
                self.support_samples.append(k)
                self.polygons[k] = regions["flat" if tau < t1 - TOL_S else "flat_with_toes" if tau < t2 - TOL_S
                                           else "ball_hinge"]
            elif tau > t_s - TOL_S and (tau < T - TOL_S or include_end):
                self.flight_tolerance_bw[k] = 0.0 if k in knot_samples else settings.flight_wrench_tolerance_bw
            self.support_bodies[k] = support_body_at(timing, tau, side)

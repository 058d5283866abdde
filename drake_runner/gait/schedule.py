"""The one contact-schedule mechanism: a spec's phase table on the time grid. For every sample it
gives the rows of the contact group (equalities, at the spline's knots) and of the clearance group,
the ZMP region, the body carrying the ground reaction, and whether the sample is in support, in
flight (zero ground wrench) or a foot's strike.

Rules, the same for every gait:

- A sample inside a phase takes that phase. A sample on a boundary takes, for the ground
  reaction (support body, ZMP region, flight), the phase starting there (unless the phase ending
  there keeps its ZMP region to its end, ``Phase.zmp_region_at_end``); for each foot the more
  constrained of its two states (more held coordinates: the flat foot at the end of mid-support,
  the hinging foot at toe-off), which implies the other.
- A foot strikes where it goes from swinging to contact: at a phase boundary, or at the start
  when, through the end-state map, it was swinging at the end. Its no-slip rows hold there (or at
  every knot with ``no_slip = "all"``); within ``STRIKE_GAP_S`` before a strike it gets no
  clearance rows (it is about to touch down).
- A phase with a start region (``Phase.zmp_region_at_start_W``) holds the ZMP there too at its first
  sample (``start_polygons``: the region where the ground reaction takes over from the phase
  before; the cold start imposes it with the strength limits, after its relaxed stage).
- An output sample (``TimeGrid.output_samples``) carries only the ground-reaction families named
  in ``at_output`` (``OUTPUT_FAMILIES``: "flight_wrench", "zmp", "friction_cone"), no foot rows.
- With an end-state map the end sample and the start sample are tied: a foot at the end whose
  image at the start strikes gets no rows (the start's rows carry them), and a foot in contact at
  the start whose image at the end is in contact too gets none (the end's rows carry them). Rows
  implied twice would make the constraint Jacobian rank-deficient.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drake_runner.constraints.selection import Row
from drake_runner.dynamics.whole_body import SampleLayout, Support
from drake_runner.gait.contact import band_rows, held_rows, unheld_clear_rows
from drake_runner.gait.spec import SIDES, FootState, GaitSpec, Phase

TOL_S = 1e-9
STRIKE_GAP_S = 1e-5    # a swinging foot clears the ground until this close to its strike


def phase_index(boundaries_s: list[float], t_s: float, starting: bool = True) -> int:
    """The phase of time t: the one starting at t if t is on a boundary (``starting``) or the one
    ending there (not ``starting``); the last phase at the end."""
    n = len(boundaries_s) - 1
    for i in range(n):
        end = boundaries_s[i + 1]
        if t_s < end - TOL_S or (not starting and t_s <= end + TOL_S):
            return i
    return n - 1


def support_at(spec: GaitSpec, t_s: float) -> Support:
    """What carries the ground reaction at time t (None: flight)."""
    return spec.phases[phase_index(spec.boundaries_s(), t_s)].support


def _stronger(a: FootState, b: FootState) -> FootState:
    return b if b.held > a.held else a


@dataclass
class ContactSchedule:
    """The phase table on the grid, keyed by sample (see the module docstring)."""

    contact_rows: dict[int, list[Row]] = field(default_factory=dict)
    clearance_rows: dict[int, list[Row]] = field(default_factory=dict)
    polygons: dict[int, np.ndarray] = field(default_factory=dict)
    start_polygons: dict[int, np.ndarray] = field(default_factory=dict)   # a phase's start region, at its first sample
    support_samples: list[int] = field(default_factory=list)
    flight_tolerance_bw: dict[int, float] = field(default_factory=dict)
    supports: list[Support] = field(default_factory=list)
    strikes: list[tuple[int, FootState]] = field(default_factory=list)    # (sample, the striking foot)
    support_closure: list[int] = field(default_factory=list)   # support samples and each support's end

    @property
    def strike_samples(self) -> list[int]:
        return [k for k, _ in self.strikes]

    @staticmethod
    def build(spec: GaitSpec, layout: SampleLayout, times_s: np.ndarray, equality_samples: set[int],
              output_samples=(), at_output: tuple[str, ...] = ()) -> "ContactSchedule":
        """The schedule of ``spec`` at the grid ``times_s``; ``equality_samples``: where held
        coordinates and the flight wrench are equalities (the knots); ``output_samples`` carry only
        the families of ``at_output``."""
        out = ContactSchedule()
        bounds = spec.boundaries_s()
        policy, end_map = spec.contact, spec.end_state
        last = len(times_s) - 1
        strike_times = _strike_times(spec)
        start_strikes = {side for side, t in strike_times if abs(t) <= TOL_S}
        images = {side: next(s for s in SIDES if end_map.foot_at_start(s) == side) for side in start_strikes}
        approaching = strike_times + [(images[side], bounds[-1]) for side in start_strikes]   # incl. at the end
        output_samples = set(map(int, output_samples))
        for k, t in enumerate(times_s):
            i_later = phase_index(bounds, t)
            later = spec.phases[i_later]
            earlier = spec.phases[phase_index(bounds, t, starting=False)]
            out.supports.append(later.support)
            if later.zmp_region_at_start_W is not None and abs(t - bounds[i_later]) <= TOL_S:
                out.start_polygons[k] = later.zmp_region_at_start_W
            if k in output_samples:
                if later.support is None and "flight_wrench" in at_output:
                    out.flight_tolerance_bw[k] = policy.flight_tolerance_bw
                if later.support is not None and "zmp" in at_output:
                    out.polygons[k] = later.zmp_region_W
                if later.support is not None and "friction_cone" in at_output:
                    out.support_samples.append(k)
                continue
            if later.support is not None:
                out.support_samples.append(k)
                keep = earlier is not later and earlier.zmp_region_at_end
                out.polygons[k] = earlier.zmp_region_W if keep else later.zmp_region_W
            else:
                out.flight_tolerance_bw[k] = 0.0 if k in equality_samples else policy.flight_tolerance_bw
            if later.support is not None or earlier.support is not None:
                out.support_closure.append(k)
            contact, clearance = out.contact_rows.setdefault(k, []), out.clearance_rows.setdefault(k, [])
            for foot in later.feet:
                state = _stronger(earlier.foot(foot.side), foot)
                if end_map is not None and k == last and end_map.foot_at_start(foot.side) in start_strikes:
                    continue                          # it strikes at the end: the start's rows hold it
                if end_map is not None and k == 0 and state.in_contact and foot.side not in start_strikes:
                    continue                          # in contact at both ends: the end's rows hold it
                strikes_here = any(side == foot.side and abs(ts - t) <= TOL_S for side, ts in strike_times)
                if strikes_here and state.in_contact:
                    out.strikes.append((k, state))
                if state.in_contact:
                    if k in equality_samples:
                        contact += held_rows(layout, state.footprint, state.mode,
                                             policy.no_slip == "all" or strikes_here)
                    else:
                        clearance += band_rows(layout, state.footprint, state.mode, policy.band_m,
                                               policy.band_horizontal)
                    clearance += unheld_clear_rows(layout, foot.side, state.mode, policy.clearance_m, spec.ground)
                elif not any(side == foot.side and 0.0 < ts - t < STRIKE_GAP_S for side, ts in approaching):
                    clearance += unheld_clear_rows(layout, foot.side, None, policy.clearance_m, spec.ground)
        if spec.strike_rows is not None:
            for k, foot in out.strikes:
                out.clearance_rows[k] += spec.strike_rows(layout, foot)
        return out


def _strike_times(spec: GaitSpec) -> list[tuple[str, float]]:
    """(side, time) of every strike: a foot swinging in one phase and in contact in the next, or in
    contact at the start while the foot it is tied to swings at the end (end-state map)."""
    bounds = spec.boundaries_s()
    out = []
    for i, phase in enumerate(spec.phases):
        for foot in phase.feet:
            if not foot.in_contact:
                continue
            if i > 0:
                before = spec.phases[i - 1].foot(foot.side)
            elif spec.end_state is not None:
                image = next(s for s in SIDES if spec.end_state.foot_at_start(s) == foot.side)
                before = spec.phases[-1].foot(image)
            else:
                continue                              # a start from standing: no strike
            if not before.in_contact:
                out.append((foot.side, bounds[i]))
    return out


def first_footprint(phases: tuple[Phase, ...], side: str):
    """The footprint of the first contact of foot ``side`` in the phase table (None if it never lands)."""
    return next((p.foot(side).footprint for p in phases if p.foot(side).in_contact), None)

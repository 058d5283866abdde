"""Published timing of foot events within stance (foot flat, heel off) as fractions of stance, by gait and speed.

Data: ``models/stance_events.toml`` (schema, ids, sources and the pooling rule in its header).  The gait builder can
use these instead of splitting support into even thirds (``running_timing.RunningTiming.phase_boundaries_s``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.errors import FieldError
from drake_runner.literature import count, number, pooled_mean, read_data_file, tables, text
from drake_runner.model.anthropometry import MODELS_DIR

STANCE_EVENTS_FILE = "stance_events.toml"
EVENT_IDS = ("foot_flat_fraction", "heel_off_fraction")
GAITS = ("running", "walking")
FOOT_STRIKES = ("rearfoot",)
FOOTWEAR = ("barefoot", "shod", "unspecified")
SPEED_RANGE_MPS = {"running": (1.5, 10.0), "walking": (0.3, 2.6)}


@dataclass(frozen=True)
class StanceEvent:
    """One published event time: ``mean`` (and ``sd``) as a fraction of stance, 0 = contact, 1 = toe-off."""

    id: str
    gait: str
    speed_mps: float
    mean: float
    sd: float | None
    n: int | None
    citation: str


def _event(path: Path, i: int, row: dict) -> StanceEvent:
    where = f"event[{i}]"
    event_id = text(path, where, row, "id", choices=EVENT_IDS)
    gait = text(path, where, row, "gait", choices=GAITS)
    lo, hi = SPEED_RANGE_MPS[gait]
    speed = number(path, where, row, "speed_mps", lo=lo, hi=hi)
    mean = number(path, where, row, "mean", lo=0.0, hi=1.0)
    sd = number(path, where, row, "sd", lo=1e-6, hi=0.5, required=False)
    n = count(path, where, row, "n", required=False)
    text(path, where, row, "foot_strike", choices=FOOT_STRIKES)
    text(path, where, row, "footwear", choices=FOOTWEAR)
    for key in ("population", "note"):
        text(path, where, row, key)
    return StanceEvent(event_id, gait, speed, mean, sd, n, text(path, where, row, "citation"))


def _check_order(path: Path, events: list[StanceEvent]) -> None:
    """Within one source, gait and speed the forefoot is down before the heel lifts."""
    by_key: dict[tuple, dict[str, float]] = {}
    for e in events:
        by_key.setdefault((e.citation, e.gait, e.speed_mps), {})[e.id] = e.mean
    for (citation, gait, speed), ids in by_key.items():
        if len(ids) == 2 and not ids["foot_flat_fraction"] < ids["heel_off_fraction"]:
            raise FieldError("event.mean", ids, f"foot_flat_fraction < heel_off_fraction for {gait} at {speed} m/s "
                                                f"({citation})", source=str(path))


def load_stance_events(path: str | Path | None = None) -> list[StanceEvent]:
    """Every ``[[event]]`` of ``models/stance_events.toml`` (or ``path``), checked."""
    p = Path(path) if path is not None else MODELS_DIR / STANCE_EVENTS_FILE
    doc = read_data_file(p, "stance event data")
    events = [_event(p, i, row) for i, row in enumerate(tables(p, "", doc, "event"))]
    _check_order(p, events)
    return events


def stance_event_fraction(event_id: str, gait: str, speed_mps: float, path: str | Path | None = None) -> float:
    """The pooled published fraction of stance at which ``event_id`` happens in ``gait`` at ``speed_mps``:
    the n-weighted mean at each listed speed, linear in speed between them, the end value outside their range."""
    if event_id not in EVENT_IDS:
        raise FieldError("event_id", event_id, f"one of {list(EVENT_IDS)}")
    if gait not in GAITS:
        raise FieldError("gait", gait, f"one of {list(GAITS)}")
    if not (isinstance(speed_mps, (int, float)) and speed_mps > 0):
        raise FieldError("speed_mps", speed_mps, "a speed > 0 m/s")
    chosen = [e for e in load_stance_events(path) if e.id == event_id and e.gait == gait]
    if not chosen:
        raise FieldError("event_id", event_id, f"an event with entries for {gait} in the data file")
    speeds = sorted({e.speed_mps for e in chosen})
    values = [pooled_mean([e.mean for e in chosen if e.speed_mps == v], [e.n for e in chosen if e.speed_mps == v])
              for v in speeds]
    return float(np.interp(speed_mps, speeds, values))

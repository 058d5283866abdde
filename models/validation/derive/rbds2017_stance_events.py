"""Foot-flat and heel-off times of rearfoot-striking runners at 2.5, 3.5 and 4.5 m/s, as fractions of stance,
from the markers and treadmill force plate of the Fukuchi, Fukuchi & Duarte 2017 running dataset (PeerJ 5:e3298;
figshare 10.6084/m9.figshare.4543435, CC BY 4.0), into ``models/stance_events.toml``.

Input: the 78 trial files ``RBDSnnnrunT25/35/45.c3d`` (26 runners) redistributed unchanged in
github.com/aaronsfox/pfjrf-methods ``data/`` at commit d23529c95bb9b1071d304cd1cfc1100de50f99e7 (the same files as
``rbds2017_running.py``, whose force-plate reading and contact detection this script reuses). Only derived numbers
are written. Needs ``c3d`` and ``scipy`` (not project dependencies).

    python models/validation/derive/rbds2017_stance_events.py DIR     # DIR holds the .c3d files

Procedure. Contacts: the plate's vertical force, zero-lag 4th-order Butterworth at 50 Hz, above 20 N for at least
60 ms (``rbds2017_running.contacts``). Markers (150 Hz, y up, mm, on the shoe): Heel.Bottom, MT1, MT5 of each foot.
The stance foot of a contact is the one whose mean height of those three markers is lower at mid-contact. Foot
strike: the dataset's own classification per runner, foot and speed (``participantInfo.csv`` columns RFSI25 ...
LFSI45, from the strike index); only contacts of a foot labelled "Rearfoot" at that speed are used. Over a contact,
h(t) = heel-marker height and m(t) = mean height of MT1 and MT5. Forefoot down (our FOOT FLAT: the forefoot touching down) = the first frame with m within DELTA_MM
of its minimum over the contact. Heel off = the start of the heel's final continuous rise: the frame after which the
heel marker's upward velocity never falls below LIFT_MPS again before toe-off (a position threshold on h is not
used: the shoe's heel marker creeps up 5-15 mm through mid-stance as the foot rolls, before the heel lifts). Both as
(frame time - force onset) / contact time. A runner's value at a speed is the median over their rearfoot
contacts (at least MIN_CONTACTS); the entry is the mean and SD over runners. DELTA_MM = 5, LIFT_MPS = 0.2 (the results for 3 and 10 mm and for 0.1 and 0.3 m/s are printed
and stated in the entries' note). Contacts with a missing marker sample, and trials without the three markers on
both feet, are skipped.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path

import c3d
import numpy as np
from scipy.signal import butter, filtfilt

sys.path.insert(0, str(Path(__file__).resolve().parent))
import toml_blocks  # noqa: E402
from rbds2017_running import CUTOFF_HZ, SPEEDS, contacts, plate_force_N  # noqa: E402

DELTA_MM = 5.0
MIN_CONTACTS = 5
SENSITIVITY_MM = (3.0, 10.0)
LIFT_MPS = 0.2
SENSITIVITY_MPS = (0.1, 0.3)
MARKERS = ("Heel.Bottom", "MT1", "MT5")
OUT = Path(__file__).resolve().parents[2] / "stance_events.toml"
OWNER = "validation/derive/rbds2017_stance_events.py"
CITATION = ("Fukuchi, Fukuchi & Duarte 2017, PeerJ 5:e3298 (running dataset, figshare 10.6084/m9.figshare.4543435, "
            "CC BY 4.0): shoe markers and treadmill force plate, files as redistributed in github.com/aaronsfox/pfjrf-methods")


def marker_heights_mm(path: Path) -> tuple[dict[str, np.ndarray], np.ndarray, float]:
    """Height (y, mm) of each foot marker ('R.Heel.Bottom', ...), a per-frame validity mask, and the frame rate."""
    with open(path, "rb") as f:
        reader = c3d.Reader(f)
        labels = [label.strip() for label in reader.point_labels]
        rate = float(reader.point_rate)
        frames = np.array([points.copy() for _, points, _ in reader.read_frames()])
    names = [f"{side}.{m}" for side in "RL" for m in MARKERS]
    idx = [labels.index(n) for n in names]
    valid = np.all(frames[:, idx, 3] >= 0.0, axis=1)
    return {n: frames[:, i, 1] for n, i in zip(names, idx)}, valid, rate


def contact_events(h: np.ndarray, m: np.ndarray, rate: float, delta_mm: float, lift_mps: float) -> tuple[int, int]:
    """(forefoot-down frame, heel-off frame) within one contact (frame 0 = its first frame).

    Forefoot down: the first frame at which the MT markers' mean height is within ``delta_mm`` of its minimum.
    Heel off: the start of the heel marker's final continuous rise, i.e. the frame after which its upward velocity
    (backward difference) never falls below ``lift_mps`` again in the contact (the slow mid-stance creep of a few mm
    as the foot rolls does not count)."""
    fore = int(np.argmax(m <= m.min() + delta_mm))
    v_mps = np.diff(h) * rate / 1000.0
    slow = np.flatnonzero(v_mps < lift_mps)
    return fore, (int(slow[-1]) + 1 if slow.size else 0)


def foot_strike_labels(directory: Path) -> dict[tuple[int, str, str], str]:
    """(subject number, side 'R'/'L', speed tag 'T25'...) -> the dataset's foot-strike label."""
    with open(directory / "participantInfo.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return {(int(r["Subject"]), side, f"T{v}"): r[f"{side}FSI{v}"] for r in rows for side in "RL" for v in (25, 35, 45)}


def trial_events(path: Path, delta_mm: float, lift_mps: float) -> list[tuple[str, float, float]]:
    """Per contact with complete markers: (stance side 'R'/'L', foot-flat fraction, heel-off fraction)."""
    force, analog_rate = plate_force_N(path)
    b, a = butter(2, CUTOFF_HZ / (analog_rate / 2))
    fz = filtfilt(b, a, force[:, 2])
    heights, valid, rate = marker_heights_mm(path)
    ratio = analog_rate / rate
    out = []
    for s, e in contacts(fz, analog_rate):
        f0, f1 = int(np.ceil(s / ratio)), int(np.floor(e / ratio))
        if f1 - f0 < 5 or f1 >= len(valid) or not valid[f0:f1 + 1].all():
            continue
        mid = (f0 + f1) // 2
        side = min("RL", key=lambda sd: np.mean([heights[f"{sd}.{mk}"][mid] for mk in MARKERS]))
        h = heights[f"{side}.Heel.Bottom"][f0:f1 + 1]
        m = 0.5 * (heights[f"{side}.MT1"][f0:f1 + 1] + heights[f"{side}.MT5"][f0:f1 + 1])
        fore, off = contact_events(h, m, rate, delta_mm, lift_mps)
        t_on, t_contact = s / analog_rate, (e - s) / analog_rate
        out.append((side, ((f0 + fore) / rate - t_on) / t_contact, ((f0 + off) / rate - t_on) / t_contact))
    return out


def runner_values(directory: Path, delta_mm: float, lift_mps: float) -> dict[float, dict[str, list[float]]]:
    """speed -> {'foot_flat_fraction': [...], 'heel_off_fraction': [...]}, one value per rearfoot-striking runner."""
    labels = foot_strike_labels(directory)
    out: dict[float, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for path in sorted(directory.glob("RBDS*run*.c3d")):
        tag = path.stem[-3:]
        subject = int("".join(c for c in path.stem.split("run")[0] if c.isdigit()))
        if tag not in SPEEDS:
            continue
        try:
            events = trial_events(path, delta_mm, lift_mps)
        except ValueError as exc:          # a marker label missing in this trial
            print(f"skipped {path.name}: {exc}")
            continue
        rear = [ev for ev in events if labels.get((subject, ev[0], tag)) == "Rearfoot"]
        if len(rear) < MIN_CONTACTS:
            continue
        out[SPEEDS[tag]]["foot_flat_fraction"].append(float(np.median([ev[1] for ev in rear])))
        out[SPEEDS[tag]]["heel_off_fraction"].append(float(np.median([ev[2] for ev in rear])))
    return out


def main(directory: Path) -> None:
    base = runner_values(directory, DELTA_MM, LIFT_MPS)
    variants = {f"forefoot threshold {d:g} mm": runner_values(directory, d, LIFT_MPS) for d in SENSITIVITY_MM} | \
               {f"heel-lift velocity {v:g} m/s": runner_values(directory, DELTA_MM, v) for v in SENSITIVITY_MPS}
    blocks = []
    for speed in sorted(base):
        for event_id, v in sorted(base[speed].items()):
            sens = "; ".join(f"{name}: {np.mean(other[speed][event_id]):.3f}" for name, other in variants.items())
            print(f"{speed} m/s {event_id}: {np.mean(v):.4f} +- {np.std(v, ddof=1):.4f} (n={len(v)}); {sens}")
            blocks.append(toml_blocks.stance_event(
                event_id, "running", speed, float(np.mean(v)), float(np.std(v, ddof=1)), len(v), "rearfoot", "shod",
                population=f"the dataset's runners labelled rearfoot strikers at {speed:g} m/s (treadmill, shod)",
                citation=CITATION,
                note=(f"Derived by {OWNER}: shoe-marker heights within force-plate contacts; forefoot threshold "
                      f"{DELTA_MM:g} mm, heel-lift velocity {LIFT_MPS:g} m/s; mean over runners of each runner's "
                      f"median. The same with other settings: {sens}.")))
    toml_blocks.replace_section(OUT, OWNER, "\n".join(blocks))


if __name__ == "__main__":
    main(Path(sys.argv[1]))

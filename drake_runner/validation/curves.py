"""Predicted curves over the gait cycle beside published group means ± SD
(``models/validation/<gait>_curves.toml``): one overlay figure per curve id that has published data
near the predicted speed.

Curve ids and their sign conventions (what the published curves were converted to):
``vertical_grf_bw``, ``anterior_grf_bw`` (forward +) over stance; ``hip_flexion_deg``,
``knee_flexion_deg``, ``ankle_dorsiflexion_deg`` and the internal moments
``hip_extension_moment_Nm_kg``, ``knee_extension_moment_Nm_kg``,
``ankle_plantarflexion_moment_Nm_kg`` over the stride (right foot strike to its next strike).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.errors import InputError
from drake_runner.results.figures import new_figure
from drake_runner.validation.measures import StrideView
from drake_runner.validation.reference import REFERENCE_DIR, SPEED_WINDOW_MPS

PERCENT = np.linspace(0.0, 100.0, 51)


@dataclass(frozen=True)
class PublishedCurve:
    id: str
    domain: str            # "stance" or "stride"
    speed_mps: float
    percent: np.ndarray
    mean: np.ndarray
    sd: np.ndarray
    n: int
    citation: str


def load_curves(gait: str, directory: Path = REFERENCE_DIR) -> list[PublishedCurve]:
    """Every ``[[curve]]`` of ``directory/<gait>_curves.toml`` (none if the file does not exist)."""
    path = Path(directory) / f"{gait}_curves.toml"
    if not path.exists():
        return []
    out = []
    for i, c in enumerate(tomllib.loads(path.read_text()).get("curve", [])):
        try:
            out.append(PublishedCurve(c["id"], c["domain"], float(c["speed_mps"]), np.asarray(c["percent"], float),
                                      np.asarray(c["mean"], float), np.asarray(c["sd"], float), int(c.get("n", 1)),
                                      c["citation"]))
        except (KeyError, TypeError, ValueError) as error:
            raise InputError(f"{path}: curve entry {i}: {error!r}") from None
    return out


def predicted_curve(view: StrideView, curve_id: str, domain: str) -> tuple[np.ndarray, np.ndarray]:
    """(percent, values) of one curve of the prediction in the published conventions."""
    signals = {
        "vertical_grf_bw": view.grf_right_bw[:, 2],
        "anterior_grf_bw": view.grf_right_bw[:, 0],
        "hip_flexion_deg": view.q_deg["r_hip_flexion"],
        "knee_flexion_deg": view.q_deg["r_knee_flexion"],
        "ankle_dorsiflexion_deg": -view.q_deg["r_ankle_flexion"],
        "hip_extension_moment_Nm_kg": -view.moment_Nm_kg["r_hip_flexion"],
        "knee_extension_moment_Nm_kg": -view.moment_Nm_kg["r_knee_flexion"],
        "ankle_plantarflexion_moment_Nm_kg": view.moment_Nm_kg["r_ankle_flexion"],
    }
    if curve_id not in signals:
        raise InputError(f"published curve id {curve_id!r}: unknown (known: {', '.join(signals)})")
    values = signals[curve_id]
    if domain == "stance":
        keep = view.stance
        percent = 100.0 * view.t_s[keep] / view.support_time_s
        return percent, values[keep]
    return 100.0 * view.t_s / view.t_s[-1], values


def curve_overlays(view: StrideView, curves: list[PublishedCurve] | None = None) -> dict:
    """{curve id: matplotlib Figure} for the published curves within the speed window."""
    curves = load_curves(view.motion) if curves is None else curves
    window = SPEED_WINDOW_MPS[view.motion]
    near: dict[str, list[PublishedCurve]] = {}
    for c in curves:
        if abs(c.speed_mps - view.speed_mps) <= window + 1e-9:
            near.setdefault(c.id, []).append(c)
    figures = {}
    for curve_id, group in near.items():
        fig, ax = new_figure()
        for c in group:
            ax.fill_between(c.percent, c.mean - 2 * c.sd, c.mean + 2 * c.sd, alpha=0.15, color="0.4", lw=0)
            ax.fill_between(c.percent, c.mean - c.sd, c.mean + c.sd, alpha=0.25, color="0.4", lw=0)
            ax.plot(c.percent, c.mean, color="0.3", lw=1, label=f"{c.citation.split(',')[0]} ({c.speed_mps:g} m/s, n={c.n})")
        percent, values = predicted_curve(view, curve_id, group[0].domain)
        ax.plot(percent, values, color="C3", lw=2, label=f"predicted ({view.speed_mps:g} m/s)")
        ax.set_xlabel(f"% of {group[0].domain}")
        ax.set_ylabel(curve_id)
        ax.legend(fontsize=7)
        ax.set_title(f"{curve_id}: prediction on published mean ± 1, 2 SD")
        figures[curve_id] = fig
    return figures

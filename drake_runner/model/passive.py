"""Passive joint moments (parallel elastic elements): the moment of the passive tissue across each body DOF,
τ_p(θ, θ̇), which the muscles need not produce.

Data: ``models/passive_moments.toml`` (sources, the conversion to our coordinates and the split rule of a
lumbar relation over our two lumbar joints in its header). Per DOF, in our coordinate θ (rad; positive τ_p, N·m,
pushes θ up), a stop below ``lower_rad`` and one above ``upper_rad`` plus linear damping:

    τ_p = k₁·exp(−k₂(θ − θ₁)) − k₃·exp(−k₄(θ₂ − θ)) − d·θ̇.

The loader re-derives every stated parameter from the row's published coefficients and refuses a file in which
they disagree. Reference subject, unscaled (``[reference] scaling = "none"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_runner.errors import FieldError
from drake_runner.literature import number, read_unscaled_data_file, tables, text
from drake_runner.model.anthropometry import MODELS_DIR
from drake_runner.model.strength import body_dof_names

PASSIVE_FILE = "passive_moments.toml"
PASSIVE_SETS = ("none", "anderson_pandy")   # ``[model] passive``: no passive moments, or those of PASSIVE_FILE
_REL_TOL = 1e-3                       # stated parameters are printed to 4 significant digits


@dataclass(frozen=True)
class PassiveRow:
    """One DOF group's passive moment in our coordinate (module docstring): the stops' reference angles
    θ₁ < θ₂ (rad), magnitudes k₁, k₃ (N·m) and rates k₂, k₄ (1/rad), and the damping d (N·m·s/rad)."""

    group: str
    dofs: tuple[str, ...]
    lower_rad: float
    lower_Nm: float
    lower_per_rad: float
    upper_rad: float
    upper_Nm: float
    upper_per_rad: float
    damping_Nms_per_rad: float


def converted_terms(source_K: list[float], source_theta_rad: list[float], sign: float,
                    series_joints: int) -> list[tuple[float, float, float]]:
    """The two terms c·exp(r(θ − θ_ref)) of a source relation K₁exp(K₂(q − θ₂)) + K₃exp(K₄(q − θ₁)) in our
    coordinate θ of one of ``series_joints`` joints in series: our angle and torque are ``sign`` × the
    source's, and each joint carries the region's moment at the region's angle ``series_joints``·θ."""
    (k1, k2, k3, k4), (theta1, theta2) = source_K, source_theta_rad
    n = series_joints
    return [(sign * c, sign * n * r, sign * ref / n) for c, r, ref in ((k1, k2, theta2), (k3, k4, theta1))]


def _stops(path: Path, where: str, terms: list[tuple[float, float, float]]) -> dict[str, float]:
    """The lower stop (c > 0, r < 0) and the upper stop (c < 0, r > 0) of two converted terms."""
    lower = [t for t in terms if t[0] > 0 and t[1] < 0]
    upper = [t for t in terms if t[0] < 0 and t[1] > 0]
    if len(lower) != 1 or len(upper) != 1:
        raise FieldError(f"{where}.source_K", [t[:2] for t in terms],
                         "one term pushing the coordinate up below its lower stop and one pushing it down above "
                         "its upper stop (after the sign conversion)", source=str(path))
    (c_lo, r_lo, ref_lo), (c_up, r_up, ref_up) = lower[0], upper[0]
    return {"lower_rad": ref_lo, "lower_Nm": c_lo, "lower_per_rad": -r_lo,
            "upper_rad": ref_up, "upper_Nm": -c_up, "upper_per_rad": r_up}


def _numbers(path: Path, where: str, row: dict, key: str, length: int) -> list[float]:
    """``row[key]`` as a list of ``length`` finite numbers."""
    value = row.get(key)
    if not isinstance(value, list) or len(value) != length or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
        raise FieldError(f"{where}.{key}", value, f"a list of {length} finite numbers", source=str(path))
    return [float(v) for v in value]


def _row(path: Path, i: int, row: dict, dof_names: tuple[str, ...]) -> PassiveRow:
    group = text(path, f"passive[{i}]", row, "group")
    where = f"passive[{group}]"
    dofs = row.get("dofs")
    if not isinstance(dofs, list) or not dofs or any(d not in dof_names for d in dofs):
        raise FieldError(f"{where}.dofs", dofs, "a list of body DOF names of models/joints.toml", source=str(path))
    for key in ("source", "source_coordinate", "damping_source", "note"):
        text(path, where, row, key)
    sign = row.get("source_angle_sign")
    if sign not in (1, -1) or isinstance(sign, bool):
        raise FieldError(f"{where}.source_angle_sign", sign, "1 or -1", source=str(path))
    n = row.get("series_joints")
    if n not in (1, 2) or isinstance(n, bool):
        raise FieldError(f"{where}.series_joints", n, "1 or 2 (the joints in series that share the relation)",
                         source=str(path))
    derived = _stops(path, where, converted_terms(_numbers(path, where, row, "source_K", 4),
                                                  _numbers(path, where, row, "source_theta_rad", 2), sign, n))
    stated = {key: number(path, where, row, key, lo=-3.2, hi=3.2) if key in ("lower_rad", "upper_rad")
              else number(path, where, row, key, lo=0.0, hi=1.0e4) for key in derived}
    for key, rule in derived.items():
        if abs(stated[key] - rule) > _REL_TOL * abs(rule) + 1e-4:
            raise FieldError(f"{where}.{key}", stated[key], f"the file's conversion gives {rule:.6g}",
                             source=str(path))
    if not stated["lower_rad"] < stated["upper_rad"]:
        raise FieldError(f"{where}.upper_rad", stated["upper_rad"], f"> lower_rad = {stated['lower_rad']}",
                         source=str(path))
    damping = number(path, where, row, "damping_Nms_per_rad", lo=0.0, hi=100.0)
    return PassiveRow(group, tuple(dofs), damping_Nms_per_rad=damping, **stated)


def load_passive_moments(path: str | Path | None = None) -> list[PassiveRow]:
    """The rows of ``models/passive_moments.toml`` (or ``path``), checked (module docstring)."""
    p = Path(path) if path is not None else MODELS_DIR / PASSIVE_FILE
    doc, ref = read_unscaled_data_file(p, "passive joint moment data")
    number(p, "reference", ref, "body_mass_kg", lo=20.0, hi=200.0)
    number(p, "reference", ref, "height_m", lo=1.0, hi=2.3)
    dof_names = body_dof_names()
    rows = [_row(p, i, row, dof_names) for i, row in enumerate(tables(p, "", doc, "passive"))]
    seen: set[str] = set()
    for row in rows:
        if seen & set(row.dofs):
            raise FieldError(f"passive[{row.group}].dofs", list(row.dofs), "each DOF in one row only", source=str(p))
        seen |= set(row.dofs)
    for j, c in enumerate(tables(p, "", doc, "context", required=False)):
        text(p, f"context[{j}]", c, "source")
    return rows


class PassiveMoments:
    """The passive moments τ_p(θ, θ̇) of the body DOFs ``dof_names`` (module docstring; zero for a DOF
    without a row), vectorised over leading axes like ``JointActuators.capacity``."""

    def __init__(self, rows: list[PassiveRow], dof_names: tuple[str, ...]):
        self.dof_names = dof_names
        n = len(dof_names)
        self.lower_rad, self.upper_rad = np.zeros(n), np.zeros(n)
        self.lower_Nm, self.upper_Nm = np.zeros(n), np.zeros(n)
        self.lower_per_rad, self.upper_per_rad = np.zeros(n), np.zeros(n)
        self.damping_Nms_per_rad = np.zeros(n)
        for row in rows:
            j = [dof_names.index(d) for d in row.dofs]
            self.lower_rad[j], self.lower_Nm[j], self.lower_per_rad[j] = row.lower_rad, row.lower_Nm, row.lower_per_rad
            self.upper_rad[j], self.upper_Nm[j], self.upper_per_rad[j] = row.upper_rad, row.upper_Nm, row.upper_per_rad
            self.damping_Nms_per_rad[j] = row.damping_Nms_per_rad

    def moment(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(τ_p, ∂τ_p/∂θ, ∂τ_p/∂θ̇) at angles ``q`` (rad) and velocities ``qd`` (rad/s), last axis = DOF:
        N·m, N·m/rad, N·m·s/rad (each DOF depends on its own θ, θ̇ only)."""
        lower = self.lower_Nm * np.exp(-self.lower_per_rad * (q - self.lower_rad))
        upper = self.upper_Nm * np.exp(-self.upper_per_rad * (self.upper_rad - q))
        tau = lower - upper - self.damping_Nms_per_rad * qd
        dtau_dq = -self.lower_per_rad * lower - self.upper_per_rad * upper
        return tau, dtau_dq, np.broadcast_to(-self.damping_Nms_per_rad, np.shape(tau)).copy()


def passive_moments(setting: str, dof_names: tuple[str, ...]) -> PassiveMoments | None:
    """The passive moments of ``[model] passive`` = ``setting`` (one of ``PASSIVE_SETS``, checked by
    ``build_human``): None for "none"."""
    return None if setting == "none" else PassiveMoments(load_passive_moments(), dof_names)

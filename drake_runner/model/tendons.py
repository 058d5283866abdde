"""Series-elastic (tendon) stiffness of the muscle-tendon units at the major joints, as rotational springs.

Data: ``models/tendons.toml`` (sources, derivations and sign conventions in its header).  For each exertion of
``models/strength_measured.toml`` that the file covers, k_theta = k_t r^2 (N m/rad) at the reference subject,
unscaled.  The loader re-derives every stated pooled value from the file's cited entries and refuses a file in
which they disagree.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from drake_runner.errors import FieldError
from drake_runner.literature import count, number, pooled_mean, read_unscaled_data_file, tables, text
from drake_runner.model.anthropometry import MODELS_DIR
from drake_runner.model.strength import body_dof_names, load_strength

TENDON_FILE = "tendons.toml"
DIRECTIONS = ("positive", "negative")
_REL_TOL = 1e-4   # stated pooled values are printed to 2 decimals


@dataclass(frozen=True)
class Tendon:
    """One exertion's series-elastic element: k_t (N/mm), moment arm r (mm), k_theta = k_t r^2 (N m/rad)."""

    exertion: str
    dofs: tuple[str, ...]
    direction: str                      # "positive" / "negative": the sign of the torque on ``dofs``
    tendon_stiffness_N_per_mm: float
    moment_arm_mm: float
    k_theta_Nm_per_rad: float


def _pooled(path: Path, where: str, entries: list[dict], key: str) -> float:
    chosen = [e for e in entries if e.get("pooled") is True]
    if not chosen:
        raise FieldError(f"{where}.pooled", None, "at least one entry with pooled = true", source=str(path))
    for i, e in enumerate(entries):
        text(path, f"{where}[{i}]", e, "source")
        if not isinstance(e.get("pooled"), bool):
            raise FieldError(f"{where}[{i}].pooled", e.get("pooled"), "true or false", source=str(path))
    means = [number(path, where, e, key, lo=0.0) for e in chosen]
    ns = [count(path, where, e, "n", required=False) for e in chosen]
    return pooled_mean(means, ns)


def _check_stated(path: Path, where: str, key: str, stated: float, rule: float) -> None:
    if abs(stated - rule) > _REL_TOL * abs(rule) + 5e-3:
        raise FieldError(f"{where}.{key}", stated, f"the file's rule gives {rule:.4f}", source=str(path))


def _tendon(path: Path, i: int, row: dict, exertions: dict[str, tuple[tuple[str, ...], str]],
            dof_names: tuple[str, ...]) -> Tendon:
    name = text(path, f"tendon[{i}]", row, "exertion", choices=sorted(exertions))
    where = f"tendon[{name}]"
    dofs = row.get("dofs")
    if not isinstance(dofs, list) or not dofs or any(d not in dof_names for d in dofs):
        raise FieldError(f"{where}.dofs", dofs, "a list of body DOF names of models/joints.toml", source=str(path))
    direction = text(path, where, row, "direction", choices=DIRECTIONS)
    strength_dofs, strength_sign = exertions[name]
    if set(dofs) != set(strength_dofs) or direction != strength_sign:
        raise FieldError(f"{where}.dofs", dofs, f"the exertion's DOFs {list(strength_dofs)} and direction "
                                                f"'{strength_sign}' in strength_measured.toml", source=str(path))
    for key in ("tendon", "note"):
        text(path, where, row, key)
    k_t = number(path, where, row, "tendon_stiffness_N_per_mm", lo=1.0, hi=1.0e5)
    r = number(path, where, row, "moment_arm_mm", lo=1.0, hi=200.0)
    k_theta = number(path, where, row, "k_theta_Nm_per_rad", lo=1.0, hi=1.0e5)
    _check_stated(path, where, "tendon_stiffness_N_per_mm", k_t,
                  _pooled(path, f"{where}.stiffness", tables(path, where, row, "stiffness"), "mean_N_per_mm"))
    _check_stated(path, where, "moment_arm_mm", r,
                  _pooled(path, f"{where}.moment_arm", tables(path, where, row, "moment_arm"), "mean_mm"))
    _check_stated(path, where, "k_theta_Nm_per_rad", k_theta, k_t * r * r / 1000.0)
    for j, c in enumerate(tables(path, where, row, "context", required=False)):
        text(path, f"{where}.context[{j}]", c, "source")
    return Tendon(name, tuple(dofs), direction, k_t, r, k_theta)


def _strength_exertions() -> dict[str, tuple[tuple[str, ...], str]]:
    """Exertion name -> (DOFs, sign) of every [[surface]] and [[isometric]] row of strength_measured.toml."""
    data = load_strength()
    return {row["exertion"]: (tuple(row["dofs"]), row["bounds"]) for row in data.surfaces + data.isometric}


def load_tendons(path: str | Path | None = None) -> dict[str, Tendon]:
    """The tendons of ``models/tendons.toml`` (or ``path``), keyed by strength exertion name."""
    p = Path(path) if path is not None else MODELS_DIR / TENDON_FILE
    doc, ref = read_unscaled_data_file(p, "tendon data")
    exertions, dof_names = _strength_exertions(), body_dof_names()
    out: dict[str, Tendon] = {}
    for i, row in enumerate(tables(p, "", doc, "tendon")):
        tendon = _tendon(p, i, row, exertions, dof_names)
        if tendon.exertion in out:
            raise FieldError(f"tendon[{i}].exertion", tendon.exertion, "each exertion once", source=str(p))
        out[tendon.exertion] = tendon
    return out


def tendon_stiffness_Nm_per_rad(path: str | Path | None = None) -> dict[str, float]:
    """k_theta (N m/rad) per strength exertion name (e.g. ``"ankle_plantarflexion"``), reference subject,
    unscaled (the data file's ``[reference] scaling = "none"``)."""
    return {name: t.k_theta_Nm_per_rad for name, t in load_tendons(path).items()}

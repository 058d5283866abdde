"""Cited literature data files (``models/*.toml``): reading them, checking their fields, and the pooled-mean rule.

Every loader of a literature table (tendons, stance events, ...) reads its file with :func:`read_data_file`,
checks each field with :func:`number`/:func:`text`/:func:`count`, and pools several sources with
:func:`pooled_mean`, so that a bad file gives the same one-line :class:`~drake_runner.errors.FieldError` naming
the file and the field everywhere.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from pathlib import Path

from drake_runner.errors import FieldError, InputError


def read_data_file(path: Path, what: str) -> dict:
    """The TOML document at ``path``; ``what`` names its content in the error if it cannot be read."""
    try:
        with Path(path).open("rb") as fh:
            return tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} ({exc})") from exc


def read_unscaled_data_file(path: Path, what: str) -> tuple[dict, dict]:
    """(document, its ``[reference]`` table) of a data file whose values are for the reference subject as
    they stand (``[reference] scaling = "none"``)."""
    doc = read_data_file(path, what)
    ref = doc.get("reference")
    if not isinstance(ref, dict):
        raise FieldError("reference", ref, "a [reference] table", source=str(path))
    text(path, "reference", ref, "scaling", choices=("none",))
    return doc, ref


def _field(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def number(path: Path, where: str, table: dict, key: str, lo: float = -math.inf, hi: float = math.inf,
           required: bool = True) -> float | None:
    """``table[key]`` as a finite float in [lo, hi] (None if absent and not required)."""
    value = table.get(key)
    if value is None and not required:
        return None
    allowed = f"a number in [{lo}, {hi}]"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not lo <= value <= hi:
        raise FieldError(_field(where, key), value, allowed, source=str(path))
    return float(value)


def count(path: Path, where: str, table: dict, key: str, required: bool = True) -> int | None:
    """``table[key]`` as a positive integer (a number of subjects); None if absent and not required."""
    value = table.get(key)
    if value is None and not required:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise FieldError(_field(where, key), value, "an integer >= 1", source=str(path))
    return value


def text(path: Path, where: str, table: dict, key: str, choices: Sequence[str] | None = None) -> str:
    """``table[key]`` as a non-empty string (one of ``choices`` if given)."""
    value = table.get(key)
    if not isinstance(value, str) or not value.strip() or (choices is not None and value not in choices):
        allowed = f"one of {list(choices)}" if choices is not None else "a non-empty string"
        raise FieldError(_field(where, key), value, allowed, source=str(path))
    return value


def tables(path: Path, where: str, doc: dict, key: str, required: bool = True) -> list[dict]:
    """``doc[key]`` as a list of tables (``[[key]]``); an empty list if absent and not required."""
    value = doc.get(key)
    if value is None and not required:
        return []
    if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
        raise FieldError(_field(where, key), value, f"one or more [[{key}]] tables", source=str(path))
    return value


def pooled_mean(means: Sequence[float], ns: Sequence[int | None]) -> float:
    """The n-weighted mean of ``means``; the unweighted mean if any ``n`` is unknown (None)."""
    if not means or len(means) != len(ns):
        raise ValueError("pooled_mean needs one n per mean and at least one mean")
    weights = [1.0] * len(means) if any(n is None for n in ns) else [float(n) for n in ns]
    return sum(w * m for w, m in zip(weights, means)) / sum(weights)

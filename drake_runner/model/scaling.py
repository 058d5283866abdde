"""Anthropometric scaling of the model data to a subject's stature and body mass.

Geometric similarity: every length (segment lengths, joint offsets, contact points, visual sizes) is
multiplied by ``s = stature / stature_ref``, every mass by ``k = body_mass / body_mass_ref``.  Radii of
gyration are stored as fractions of segment length, so inertias scale as ``k * s**2`` automatically.
Joint axes, angle limits and COM fractions are unchanged.  Torque limits are not scaled here (use
``build_human(torque_scale=...)``).
"""

from __future__ import annotations

from dataclasses import replace

from drake_runner.errors import InputError
from drake_runner.model.anthropometry import FootPoint, ModelData


def scale_model_data(data: ModelData, *, stature_m: float | None = None, body_mass_kg: float | None = None) -> ModelData:
    """Return ``data`` scaled to ``stature_m`` (m) and ``body_mass_kg`` (kg); ``None`` keeps the reference."""
    for label, value in (("stature_m", stature_m), ("body_mass_kg", body_mass_kg)):
        if value is not None and not (value > 0 and value < 1e3):
            raise InputError(f"scaling: argument '{label}' = {value!r} must be a positive number")
    s = 1.0 if stature_m is None else stature_m / data.stature_m
    k = 1.0 if body_mass_kg is None else body_mass_kg / data.body_mass_kg
    if s == 1.0 and k == 1.0:
        return data
    segments = {
        name: replace(
            seg,
            origin_m=seg.origin_m * s,
            length_m=seg.length_m * s,
            start_m=seg.start_m * s,
            radius_m=seg.radius_m * s,
            mass_kg=seg.mass_kg * k,
        )
        for name, seg in data.segments.items()
    }
    points = [FootPoint(p.name, p.segment, p.p_m * s) for p in data.foot_points]
    boxes = {name: (c * s, size * s) for name, (c, size) in data.foot_boxes.items()}
    return replace(
        data,
        stature_m=data.stature_m * s,
        body_mass_kg=data.body_mass_kg * k,
        segments=segments,
        foot_points=points,
        foot_boxes=boxes,
    )

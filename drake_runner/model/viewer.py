"""Show the human in Drake's Meshcat: the neutral standing pose with the foot contact points marked."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform

from drake_runner.model.human import HumanModel, build_human

CONTACT_RGBA = {"heel": Rgba(0.95, 0.75, 0.1, 1.0), "ball": Rgba(0.1, 0.8, 0.3, 1.0), "toe": Rgba(0.2, 0.6, 1.0, 1.0)}


def show_model(meshcat: Meshcat, model: HumanModel | None = None, q: np.ndarray | None = None, *,
               marker_radius_m: float = 0.008) -> HumanModel:
    """Draw ``model`` (built with scene graph; default: a new one) at ``q`` (default: standing pose) in
    ``meshcat``; contact points are spheres under ``/contact_points/<name>`` (heel yellow, ball green, toe
    blue).  Returns the model (its ``diagram`` built, with a ``MeshcatVisualizer``)."""
    if model is None:
        model = build_human(with_scene_graph=True)
    diagram = model.build_diagram(meshcat)
    if q is None:
        q = model.standing_positions()
    context = diagram.CreateDefaultContext()
    plant_context = model.plant.GetMyMutableContextFromRoot(context)
    model.plant.SetPositions(plant_context, q)
    diagram.ForcedPublish(context)
    for name, point in model.contact_points.items():
        path = f"/contact_points/{name}"
        meshcat.SetObject(path, Sphere(marker_radius_m), CONTACT_RGBA[name.split("_")[1]])
        meshcat.SetTransform(path, RigidTransform(model.p_WC(plant_context, point)))
    return model

"""The thesis's virtual branch: six 1-DOF joints through massless links from the world to a body.

``base_x, base_y, base_z`` slide along world x, y, z; ``base_yaw, base_pitch, base_roll`` turn about
z, then the new y, then the new x (intrinsic z-y-x), all at the body's origin. Unlike Drake's
``RpyFloatingJoint`` (whose velocities are angular velocity), these coordinates have q̇ = v, so the
B-spline derivatives are the generalized velocities, and the first six generalized forces are the
branch's force along world axes and moments about the three rotation axes.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, SpatialInertia

from drake_runner.dynamics.whole_body import BASE_JOINT_NAMES

_AXES = {"base_x": (PrismaticJoint, (1, 0, 0)), "base_y": (PrismaticJoint, (0, 1, 0)),
         "base_z": (PrismaticJoint, (0, 0, 1)), "base_yaw": (RevoluteJoint, (0, 0, 1)),
         "base_pitch": (RevoluteJoint, (0, 1, 0)), "base_roll": (RevoluteJoint, (1, 0, 0))}


def add_virtual_base(plant: MultibodyPlant, body, model_instance) -> None:
    """Connect ``body`` to the world through the virtual branch; call before ``Finalize()``."""
    massless = SpatialInertia.Zero()
    parent = plant.world_frame()
    for i, name in enumerate(BASE_JOINT_NAMES):
        is_last = i == len(BASE_JOINT_NAMES) - 1
        child = body.body_frame() if is_last else plant.AddRigidBody(
            f"{name}_link", model_instance, massless).body_frame()
        joint_type, axis = _AXES[name]
        plant.AddJoint(joint_type(name, parent, child, np.array(axis, float)))
        parent = child

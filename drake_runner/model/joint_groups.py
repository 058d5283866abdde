"""Joint groups: the body DOFs whose torque limits share one strength scale in the per-joint strength
study (``drake-runner strength --per-joint``), read from ``models/joint_groups.toml``.

A group (``hip``, ``knee``, ``ankle``, ...) holds the DOFs of both sides; every body DOF of
``models/joints.toml`` is in exactly one group, so every torque limit gets a scale. The single-scale
study is the one-group case (``JointGroups.single``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from drake_runner.errors import FieldError
from drake_runner.literature import read_data_file, tables, text
from drake_runner.model.anthropometry import MODELS_DIR
from drake_runner.model.strength import body_dof_names

GROUP_FILE = "joint_groups.toml"
ALL_JOINTS = "all joints"   # the single-scale study's one group


@dataclass(frozen=True)
class JointGroups:
    """Named groups of body DOFs (``dofs[g]`` the DOF names of group ``names[g]``)."""

    names: tuple[str, ...]
    dofs: tuple[tuple[str, ...], ...]

    @staticmethod
    def single(dof_names: tuple[str, ...] | None = None) -> "JointGroups":
        """One group, ``ALL_JOINTS``, of every body DOF (default: those of models/joints.toml)."""
        return JointGroups((ALL_JOINTS,), (tuple(body_dof_names() if dof_names is None else dof_names),))

    def of_coordinates(self, coordinate_names: list[str]) -> tuple[int, ...]:
        """The group index of each generalized coordinate (−1: in no group, e.g. the virtual base)."""
        where = {d: g for g, dofs in enumerate(self.dofs) for d in dofs}
        return tuple(where.get(name, -1) for name in coordinate_names)


def load_joint_groups(path: str | Path | None = None) -> JointGroups:
    """The groups of ``models/joint_groups.toml`` (or ``path``). Every group needs a unique ``name``
    and a non-empty list ``dofs`` of body DOF names; every body DOF must be in exactly one group.
    A bad file raises a one-line ``FieldError`` naming the file and the field."""
    path = Path(path) if path is not None else MODELS_DIR / GROUP_FILE
    doc = read_data_file(path, "joint groups")
    body = body_dof_names()
    names, dofs, seen = [], [], {}
    for i, row in enumerate(tables(path, "", doc, "group")):
        name = text(path, f"group[{i}]", row, "name")
        if name in names:
            raise FieldError(f"group[{i}].name", name, "a name no other group has", source=str(path))
        members = row.get("dofs")
        if not isinstance(members, list) or not members or not all(isinstance(d, str) for d in members):
            raise FieldError(f"group[{name}].dofs", members, "a non-empty list of body DOF names of "
                             "models/joints.toml", source=str(path))
        for d in members:
            if d not in body:
                raise FieldError(f"group[{name}].dofs", d, "a body DOF name of models/joints.toml "
                                 "(e.g. 'r_knee_flexion')", source=str(path))
            if d in seen:
                raise FieldError(f"group[{name}].dofs", d, f"a DOF of no other group (it is in "
                                 f"'{seen[d]}')", source=str(path))
            seen[d] = name
        names.append(name)
        dofs.append(tuple(members))
    missing = [d for d in body if d not in seen]
    if missing:
        raise FieldError("group", missing, "every body DOF of models/joints.toml in one group",
                         source=str(path))
    return JointGroups(tuple(names), tuple(dofs))


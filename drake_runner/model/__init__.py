"""The 55-DOF human model: data in ``models/`` -> SDF in ``sdf/`` -> Drake ``MultibodyPlant``.

Use :func:`drake_runner.model.human.build_human`; see ``models/README.md`` for frames and conventions.
"""

from drake_runner.model.human import ContactPoint, HumanModel, build_human

__all__ = ["ContactPoint", "HumanModel", "build_human"]

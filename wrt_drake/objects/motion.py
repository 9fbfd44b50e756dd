"""An object's fitted motion parameters: the file ``motion/NAME.yaml`` beside its object file's folder.

``wrt-drake fit-motion`` fits the stay/bump transition model to campaign records
(:mod:`wrt_drake.belief.motion_fit`) and writes it here; :func:`~wrt_drake.objects.spec.load_object` reads it
into ``ObjectSpec.motion``, and the object's state estimator uses it. For the object file
``DIR/objects/NAME.yaml`` the motion file is ``DIR/motion/NAME.yaml`` (bundled objects:
``models/motion/NAME.yaml``, as their WRTs are ``models/wrts/NAME.yaml``). An object without one keeps the fixed
model ``BumpModel()``. The schema (SI units; sigmas in ``d_p`` metres, 1 cm ~ 0.1 rad)::

    object: box                     # required: the object's name (must match the object file's)
    by: wrt                         # optional: object (default), wrt or contact: how ``groups`` are keyed
    default:                        # required: the object's model
      p_bump: 0.05                  #   in (0, 1)
      sigma_stay: 0.0008            #   > 0
      sigma_bump: 0.004             #   > 0
      metres_per_unit_force: 0.01   #   >= 0
      radians_per_unit_torque: 1.0  #   >= 0
    groups:                         # optional: a group's own model (a WRT name, or ``arm`` / ``fingers``)
      goal: {p_bump: ..., ...}
    fit: {...}                      # optional, free-form: how the parameters were fitted (not read)

The loader is strict (:mod:`wrt_drake.typed_yaml`): an unknown key or a bad value is an
:class:`~wrt_drake.objects.spec.ObjectSpecError` naming the file and the key path. This module does not import
pydrake.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from wrt_drake.typed_yaml import NonNegativeFloat, PositiveFloat, Text, Transform, finite

MOTION_DIR_NAME = "motion"
GROUPINGS = ("object", "wrt", "contact")


@dataclass(frozen=True)
class BumpParameters:
    """The stay/bump mixture's parameters (those of :class:`~wrt_drake.belief.transition.BumpModel`)."""

    p_bump: Annotated[float, finite, lambda p: None if 0.0 < p < 1.0 else "must be in (0, 1)"]
    sigma_stay: PositiveFloat
    sigma_bump: PositiveFloat
    metres_per_unit_force: NonNegativeFloat
    radians_per_unit_torque: NonNegativeFloat

    def as_dict(self) -> dict:
        return {"p_bump": self.p_bump, "sigma_stay": self.sigma_stay, "sigma_bump": self.sigma_bump,
                "metres_per_unit_force": self.metres_per_unit_force,
                "radians_per_unit_torque": self.radians_per_unit_torque}


def _sorted_items(groups: dict) -> tuple:
    return tuple(sorted(groups.items()))


@dataclass(frozen=True)
class ObjectMotion:
    """What a motion file says (schema: module docstring); ``groups`` as sorted ``(key, parameters)`` pairs."""

    object: Text
    default: BumpParameters
    by: Text = field(default="object", metadata={"choices": GROUPINGS})
    groups: tuple[tuple[str, BumpParameters], ...] = field(
        default=(), metadata={"load_as": Annotated[dict[str, BumpParameters], Transform(_sorted_items)]})
    fit: Any = field(default=None, compare=False)
    source: Path | None = field(default=None, compare=False, metadata={"yaml": False})

    def to_document(self) -> dict:
        """The YAML document of this motion (the inverse of loading it)."""
        document = {"object": self.object, "by": self.by, "default": self.default.as_dict()}
        if self.groups:
            document["groups"] = {key: parameters.as_dict() for key, parameters in self.groups}
        if self.fit is not None:
            document["fit"] = self.fit
        return document


def motion_path(object_file: Path, name: str) -> Path:
    """The motion file of the object ``name`` defined in ``object_file`` (see the module docstring)."""
    return Path(object_file).parent.parent / MOTION_DIR_NAME / f"{name}.yaml"

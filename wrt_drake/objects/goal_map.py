"""An object's measured success map: the file ``goal_maps/NAME.npz`` beside its object file's folder.

``wrt-drake calibrate-goal --map`` measures ``P_s`` (:mod:`wrt_drake.objects.success_map`) in physics and writes it
here; :func:`~wrt_drake.objects.spec.load_object` reads it into ``ObjectSpec.success_map``, and the object's
goal set ``W_G`` (:func:`~wrt_drake.task.object_goal.goal_offset_region`) carries it, so the risk counts each
displacement's measured probability of success instead of the inscribed ``offset_tolerance`` region. For the
object file ``DIR/objects/NAME.yaml`` the map is ``DIR/goal_maps/NAME.npz`` (bundled objects:
``models/goal_maps/NAME.npz``, as their motion models are ``models/motion/NAME.yaml``). An object without one
keeps its ``offset_tolerance`` region.

The file is a numpy ``.npz`` archive with the arrays ``values`` (n_x, n_y, n_theta: ``P_s`` in [0, 1] at the
lattice points), ``outcomes`` (the same shape: the 0/1 physics outcomes), ``lower`` and ``spacing`` (3: the
first lattice point and the spacing, m, m, rad) and ``info`` (a JSON text: the object's name under
``object``, the robot, the lattice, how it was smoothed). It is written atomically (a reader never sees a
half-written file). This module does not import pydrake.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from wrt_drake.cache import atomic_write_bytes
from wrt_drake.objects.success_map import SuccessMap

GOAL_MAP_DIR_NAME = "goal_maps"
ARRAYS = ("values", "outcomes", "lower", "spacing", "info")


class GoalMapError(ValueError):
    """A success map file is malformed, or belongs to another object; the message names the file."""


def goal_map_path(object_file: Path, name: str) -> Path:
    """The success map file of the object ``name`` defined in ``object_file`` (see the module docstring)."""
    return Path(object_file).parent.parent / GOAL_MAP_DIR_NAME / f"{name}.npz"


def save_goal_map(path: Path, success_map: SuccessMap) -> None:
    """Write ``success_map`` to ``path`` atomically (its ``info`` must name the object)."""
    if "object" not in success_map.info:
        raise ValueError("a success map's info must name its object")
    outcomes = success_map.outcomes if success_map.outcomes is not None else np.full(success_map.values.shape, np.nan)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, values=success_map.values, outcomes=np.asarray(outcomes, dtype=float),
                        lower=np.asarray(success_map.lower), spacing=np.asarray(success_map.spacing),
                        info=np.array(json.dumps(success_map.info, sort_keys=True)))
    atomic_write_bytes(path, buffer.getvalue())


def load_goal_map(path: Path, name: str) -> SuccessMap | None:
    """The success map at ``path`` for the object ``name`` (None if there is none); a malformed one, or one of
    another object, raises :class:`GoalMapError` naming the file."""
    path = Path(path)
    if not path.is_file():
        return None
    where = f"{path.parent.name}/{path.name}"
    try:
        with np.load(path, allow_pickle=False) as archive:
            missing = [key for key in ARRAYS if key not in archive.files]
            if missing:
                raise GoalMapError(f"{where}: missing array(s) {', '.join(missing)}")
            arrays = {key: archive[key] for key in ARRAYS}
    except GoalMapError:
        raise
    except (OSError, ValueError) as err:
        raise GoalMapError(f"{where}: not a success map archive: {err}") from err
    try:
        info = json.loads(str(arrays["info"]))
    except json.JSONDecodeError as err:
        raise GoalMapError(f"{where}: info is not JSON: {err}") from err
    if not isinstance(info, dict) or info.get("object") != name:
        found = info.get("object") if isinstance(info, dict) else None
        raise GoalMapError(f"{where}: object: {found!r} is not the object {name!r} it sits beside")
    if arrays["lower"].shape != (3,) or arrays["spacing"].shape != (3,):
        raise GoalMapError(f"{where}: lower and spacing must hold 3 numbers each")
    outcomes = arrays["outcomes"]
    if outcomes.shape != arrays["values"].shape:
        raise GoalMapError(f"{where}: outcomes of shape {outcomes.shape} differ from values {arrays['values'].shape}")
    try:
        return SuccessMap(lower=tuple(arrays["lower"]), spacing=tuple(arrays["spacing"]), values=arrays["values"],
                          outcomes=None if np.isnan(outcomes).any() else outcomes, info=info)
    except ValueError as err:
        raise GoalMapError(f"{where}: {err}") from err

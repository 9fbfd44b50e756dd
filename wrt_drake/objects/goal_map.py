"""An object's measured success maps, one per robot: the files ``goal_maps/NAME.npz`` (the floating hand's) and
``goal_maps/NAME.ROBOT.npz`` (another robot's: ``NAME.wam.npz`` for the WAM) beside its object file's folder.

``wrt-drake calibrate-goal --map --robot ROBOT`` measures ``P_s`` (:mod:`wrt_drake.objects.success_map`) in
physics on that robot and writes it to that robot's file; :func:`~wrt_drake.objects.spec.load_object` reads the
floating hand's into ``ObjectSpec.success_map`` and every other robot's into ``ObjectSpec.robot_success_maps``,
and the object's goal set ``W_G`` (:func:`~wrt_drake.task.object_goal.goal_offset_region`) carries the map of the
robot it is built for, so the risk counts each displacement's measured probability of success instead of the
inscribed ``offset_tolerance`` region. For the object file ``DIR/objects/NAME.yaml`` the maps are
``DIR/goal_maps/NAME[.ROBOT].npz`` (bundled objects: ``models/goal_maps/``, as their motion models are
``models/motion/NAME.yaml``). An object without a map keeps its ``offset_tolerance`` region.

Why one map per robot: ``P_s`` is a property of the goal WRT as a robot runs it, not of the object alone. The
WAM's goal WRT differs from the floating hand's for several objects (``goal_grasp.wam_approach``,
``wam_backoff_m``) and its arm yields where the gantry does not, so a map measured on the floating hand is not
the WAM's. The floating hand's file keeps its old name, so every floating-hand episode reads exactly what it
read before the WAM had maps. A robot without a map of its own borrows the floating hand's (the goal set says
so: :func:`~wrt_drake.task.object_goal.goal_success_map`).

The file is a numpy ``.npz`` archive with the arrays ``values`` (n_x, n_y, n_theta: ``P_s`` in [0, 1] at the
lattice points), ``outcomes`` (the same shape: the 0/1 physics outcomes), ``lower`` and ``spacing`` (3: the
first lattice point and the spacing, m, m, rad) and ``info`` (a JSON text: the object's name under
``object``, the robot it was measured on under ``robot``, the lattice, how it was smoothed). Loading checks
both names against the file's: a map of another object, or of another robot (a floating hand's map in the
WAM's file), is an error naming the file. It is written atomically (a reader never sees a half-written
file). This module does not import pydrake.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from wrt_drake.cache import atomic_write_bytes
from wrt_drake.objects.success_map import SuccessMap
from wrt_drake.scenario import ROBOTS

GOAL_MAP_DIR_NAME = "goal_maps"
#: The robot whose map file has no robot in its name (``NAME.npz``): the floating hand.
DEFAULT_ROBOT = "floating"
ARRAYS = ("values", "outcomes", "lower", "spacing", "info")


class GoalMapError(ValueError):
    """A success map file is malformed, or belongs to another object; the message names the file."""


def goal_map_path(object_file: Path, name: str, robot: str = DEFAULT_ROBOT) -> Path:
    """The file of the success map measured on ``robot`` of the object ``name`` defined in ``object_file``:
    ``goal_maps/NAME.npz`` for the floating hand, ``goal_maps/NAME.ROBOT.npz`` for another robot."""
    if robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}; choose from {', '.join(ROBOTS)}")
    file_name = f"{name}.npz" if robot == DEFAULT_ROBOT else f"{name}.{robot}.npz"
    return Path(object_file).parent.parent / GOAL_MAP_DIR_NAME / file_name


def load_goal_maps(object_file: Path, name: str) -> dict[str, SuccessMap]:
    """The success maps of the object ``name`` defined in ``object_file``, by the robot they were measured on
    (only the robots that have one; see :func:`load_goal_map` for the errors)."""
    maps = {}
    for robot in ROBOTS:
        success_map = load_goal_map(goal_map_path(object_file, name, robot), name, robot)
        if success_map is not None:
            maps[robot] = success_map
    return maps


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


def load_goal_map(path: Path, name: str, robot: str | None = None) -> SuccessMap | None:
    """The success map at ``path`` for the object ``name`` (None if there is none); a malformed one, one of
    another object, or (given ``robot``) one whose info names another robot (or none) raises
    :class:`GoalMapError` naming the file."""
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
    if robot is not None and info.get("robot") != robot:
        raise GoalMapError(f"{where}: robot: {info.get('robot')!r} is not the robot {robot!r} this file is for "
                           f"(the map files of {name}: {_file_names(name)})")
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


def _file_names(name: str) -> str:
    """The map files of the object ``name``, with the robot each is for (for error messages)."""
    return ", ".join(f"{goal_map_path(Path('objects') / 'x', name, robot).name} ({robot})" for robot in ROBOTS)

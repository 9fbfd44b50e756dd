"""Drake's Meshcat, bound to localhost, with its camera on the scene, and saving a self-contained HTML replay."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wrt_drake.cache import atomic_write_text

#: Where the camera looks from, relative to what it looks at: from the robot's left (-y), a little in front
#: (+x, the side away from the WAM's base) and above, so that the hand's approach runs across the view.
VIEW_DIRECTION = np.array([0.25, -1.0, 0.6])
#: Camera distance from its target (m): the floating hand works within ~0.4 m of the object; the WAM's arm
#: reaches from its base 0.75 m behind the object and rises about 1 m.
VIEW_DISTANCE_M = {"floating": 1.1, "wam": 2.0}
#: The point looked at, above the table top (m), for each robot; for the WAM it is moved this fraction of
#: the way from the object toward the arm's base, so that both are in view.
TARGET_HEIGHT_M = {"floating": 0.1, "wam": 0.3}
TOWARD_BASE = {"floating": 0.0, "wam": 0.35}


def camera_framing(scenario) -> tuple[np.ndarray, np.ndarray]:
    """``(p_WC, p_WT)``: the camera position and the point it looks at (world, m) that frame the table top
    about the object's nominal pose, and for the WAM its arm: ``p_WT`` is the nominal pose's ``(x, y)``
    moved ``TOWARD_BASE`` of the way to the WAM's base, ``TARGET_HEIGHT_M`` up; ``p_WC = p_WT + d u`` with
    ``u`` the unit :data:`VIEW_DIRECTION` and ``d`` the robot's :data:`VIEW_DISTANCE_M`."""
    robot = scenario.robot
    x, y, _ = scenario.nominal_pose.as_vector()
    object_xy = np.array([x, y])
    target_xy = object_xy + TOWARD_BASE[robot] * (np.asarray(scenario.wam_base[:2], dtype=float) - object_xy)
    p_WT = np.array([target_xy[0], target_xy[1], TARGET_HEIGHT_M[robot]])
    p_WC = p_WT + VIEW_DISTANCE_M[robot] * VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    return p_WC, p_WT


def frame_scene(meshcat, scenario) -> None:
    """Point ``meshcat``'s camera at the scene (:func:`camera_framing`); a browser that connects later, and a
    replay saved with ``StaticHtml()``, open on this view (Meshcat keeps the camera's pose and target)."""
    p_WC, p_WT = camera_framing(scenario)
    meshcat.SetCameraPose(p_WC, p_WT)


def start_meshcat(scenario=None):
    """A Meshcat server on localhost (port chosen by Drake, 7000 upwards); given the ``scenario``, its camera
    is framed on the table and the object (:func:`frame_scene`)."""
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost"))
    if scenario is not None:
        frame_scene(meshcat, scenario)
    return meshcat


def save_replay(meshcat, visualizer, path: Path, diagram=None, context=None) -> Path:
    """Publish ``visualizer``'s recording and write Meshcat's static HTML to ``path`` atomically. Given the
    ``diagram`` and its root ``context``, first force a publish of every visualiser in it, so that the replay
    ends with the state the simulation ended in (e.g. the belief after the last update)."""
    if diagram is not None and context is not None:
        diagram.ForcedPublish(context)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    path = Path(path)
    atomic_write_text(path, meshcat.StaticHtml())
    return path

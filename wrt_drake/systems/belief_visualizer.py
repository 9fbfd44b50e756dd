"""BeliefMeshcatVisualizer: what the robot believes, drawn in Drake's Meshcat next to what is.

Inputs (all abstract except ``updated_through``):

- ``belief`` (Belief) and ``updated_through`` (vector of 1: the id of the last result folded in) from the
  BeliefEstimatorSystem;
- ``X_WO_map`` (RigidTransform): the MAP pose, from the same estimator;
- ``result`` (ExecutionResult or None): the executor's report of the last action (its observation's contacts);
- ``log`` (EpisodeLog, optional): the decision procedure's log (the risk and the count of actions).

On a periodic publish event (``publish_period``, simulated time; a per-step event only keeps the executor's
latest result, which it reports only until the next request starts) it sets in Meshcat, under ``prefix``
(default ``/wrt``):

- ``/wrt/map_ghost``: the object's estimator mesh, translucent, at the MAP pose ``X_WO_map``;
- ``/wrt/belief/update_<n>``: the belief after ``n`` updates as a point cloud: the ``max_cells`` most probable
  cells (and only those within ``dynamic_range`` decades of the MAP cell), each drawn as a tick from its
  position (x, y) in the direction theta, ``tick_length`` long, with a point at the tick's head coloured by
  its probability on a log scale (:func:`probability_colour`: the MAP cell gets the top colour), at height
  ``cloud_z`` (default 5 mm above the object's top, so the object does not hide it);
- ``/wrt/contacts/action_<id>/<aspect>_<sensor>``: the contacts the last action's observation reported, as
  arrows ending at the contact point and pointing along ``-n_W`` (the push of the hand on the object),
  ``ARROW_BASE_M + ARROW_M_PER_N * force`` long (at most ``ARROW_MAX_M``; pads, which sense no force,
  ``ARROW_BASE_M``); fingertip sensors orange, pads cyan;
- ``/wrt/text/<k>``: the step, the risk of the final grasp when the decision was taken, the WRT and the count
  of actions, as stroke text (:mod:`wrt_drake.systems.stroke_text`; Meshcat has no text object that a
  recording keeps, and its buttons and sliders are not in a saved replay), in a vertical plane facing +x.

A cloud, a contact set or a text, once drawn, is never redrawn: the next one is drawn at a new path and the
previous one hidden. The changes are also keyed into Meshcat's recording (``SetProperty(path, "visible", ...,
time_in_recording)`` and ``SetTransform(..., time_in_recording)``, ignored when Meshcat is not recording),
so that a replay saved with ``StaticHtml()`` shows each belief, contact set and text when it was current.
Every publish keys the currently visible elements again, so a recording started after the diagram's
initialisation (e.g. by ``MeshcatVisualizer.StartRecording()`` in ``run_episode``'s ``prepare``) is complete.

The drawing state (which element is shown) is kept in the system object, not in the context, like Drake's
own MeshcatVisualizer: one visualiser draws one simulation at a time; an initialisation event clears it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, MeshcatCone, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import EventStatus, LeafSystem

from wrt_drake.belief.grid import Belief
from wrt_drake.systems.episode_step import executed_actions
from wrt_drake.systems.stroke_text import text_segments

PREFIX = "/wrt"

#: Log-scale colour map, anchors from the lowest shown probability (0) to the MAP cell's (1): dark violet,
#: teal, yellow (viridis-like).
COLOUR_ANCHORS = np.array([[0.267, 0.005, 0.329], [0.128, 0.567, 0.551], [0.993, 0.906, 0.144]])
GHOST_RGBA = (0.25, 0.55, 1.0, 0.35)
TICK_RGBA = (0.35, 0.35, 0.35, 1.0)
FINGERTIP_RGBA = (1.0, 0.45, 0.0, 1.0)
PAD_RGBA = (0.0, 0.8, 0.9, 1.0)
TEXT_RGBA = (0.05, 0.05, 0.05, 1.0)
ARROW_BASE_M = 0.03
ARROW_M_PER_N = 0.001
ARROW_MAX_M = 0.08
ARROW_RADIUS_M = 0.002
ARROW_HEAD_M = 0.012


def most_probable_cells(belief: Belief, max_cells: int = 400, dynamic_range: float = 4.0):
    """The flat indices of the ``max_cells`` most probable cells with ``b(w) >= b_max 10^-dynamic_range``,
    most probable first (ties in C order), and their probabilities."""
    p = belief.p.ravel()
    keep = np.flatnonzero(p >= p.max() * 10.0 ** (-dynamic_range))
    order = np.lexsort((keep, -p[keep]))[:max_cells]
    chosen = keep[order]
    return chosen, p[chosen]


def probability_colour(probability, p_max: float, dynamic_range: float = 4.0) -> np.ndarray:
    """RGB in [0, 1] for cells of probability ``probability``: ``s = 1 + log10(p / p_max) / dynamic_range``
    clipped to [0, 1], mapped piecewise-linearly through :data:`COLOUR_ANCHORS` (s = 1: the top colour)."""
    p = np.atleast_1d(np.asarray(probability, dtype=float))
    s = 1.0 + np.log10(np.maximum(p, 1e-300) / p_max) / dynamic_range
    s = np.clip(s, 0.0, 1.0) * (len(COLOUR_ANCHORS) - 1)
    lower = np.minimum(np.floor(s).astype(int), len(COLOUR_ANCHORS) - 2)
    frac = (s - lower)[:, None]
    return COLOUR_ANCHORS[lower] * (1 - frac) + COLOUR_ANCHORS[lower + 1] * frac


def cloud_geometry(belief: Belief, cloud_z: float, tick_length: float, max_cells: int = 400,
                   dynamic_range: float = 4.0):
    """The cloud of :func:`most_probable_cells`: tick tails and heads (3 x N, world, metres), the heads'
    RGB colours (N x 3 in [0, 1]) and the cells' probabilities."""
    cells, p = most_probable_cells(belief, max_cells, dynamic_range)
    w = belief.grid.poses().reshape(-1, 3)[cells]
    tails = np.stack([w[:, 0], w[:, 1], np.full(len(w), cloud_z)])
    heads = tails + tick_length * np.stack([np.cos(w[:, 2]), np.sin(w[:, 2]), np.zeros(len(w))])
    return tails, heads, probability_colour(p, belief.p.max(), dynamic_range), p


def _rotation_z_to(direction: np.ndarray) -> RotationMatrix:
    """A rotation whose z axis is the unit vector ``direction``."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


def arrow_length(force: float) -> float:
    """Arrow length (m) for a contact force (N); NaN (a pad) gives the base length."""
    if not np.isfinite(force):
        return ARROW_BASE_M
    return float(min(ARROW_BASE_M + ARROW_M_PER_N * force, ARROW_MAX_M))


@dataclass
class _Layer:
    """Which element of one kind (cloud, contacts, text) is visible, and what it shows."""

    key: object = None
    path: str | None = None
    count: int = 0


class BeliefMeshcatVisualizer(LeafSystem):
    """Draws the belief, the MAP ghost, the last contacts and the decision's risk in Meshcat (see the
    module docstring)."""

    def __init__(self, meshcat, initial_belief: Belief, object_vertices_O: np.ndarray, object_faces: np.ndarray,
                 publish_period: float = 0.1, prefix: str = PREFIX, max_cells: int = 400,
                 dynamic_range: float = 4.0, cloud_z: float | None = None, tick_length: float | None = None,
                 text_X_WT: np.ndarray | None = None, text_height: float = 0.025, point_size: float = 0.006):
        super().__init__()
        self._meshcat = meshcat
        self._prefix = prefix.rstrip("/")
        self._vertices = np.asarray(object_vertices_O, dtype=float).T.copy()          # 3 x N, in O
        self._faces = np.asarray(object_faces, dtype=np.int32).T.copy()               # 3 x M
        self._max_cells, self._range = int(max_cells), float(dynamic_range)
        self._cloud_z = float(np.max(self._vertices[2]) + 0.005) if cloud_z is None else float(cloud_z)
        half = initial_belief.grid.half_extent
        self._tick = (float(np.clip(0.25 * min(half[0], half[1]), 0.004, 0.02)) if tick_length is None
                      else float(tick_length))
        if text_X_WT is None:
            x0, y0, _ = initial_belief.grid.center
            R_WT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])   # x_T = +y_W, y_T = +z_W
            text_X_WT = np.eye(4)
            text_X_WT[:3, :3], text_X_WT[:3, 3] = R_WT, [x0, y0 - 0.3, 0.65]
        self._text_X_WT = RigidTransform(np.asarray(text_X_WT, dtype=float))
        self._text_height = float(text_height)
        self._point_size = float(point_size)

        self._belief_port = self.DeclareAbstractInputPort("belief", AbstractValue.Make(initial_belief))
        self._updated_port = self.DeclareVectorInputPort("updated_through", 1)
        self._map_port = self.DeclareAbstractInputPort("X_WO_map", AbstractValue.Make(RigidTransform()))
        self._result_port = self.DeclareAbstractInputPort("result", AbstractValue.Make(None))
        self._log_port = self.DeclareAbstractInputPort("log", AbstractValue.Make(None))
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)      # e.g. once more before a replay is saved
        # The executor reports a result only until it starts the next request, which may be sooner than the
        # next periodic publish: catch every result at the end of every simulator step.
        self.DeclarePerStepPublishEvent(self._capture_result)
        self._layers = {name: _Layer() for name in ("belief", "contacts", "text")}
        self._last_result = None

    # ------------------------------------------------------------------------------------------ paths
    def path(self, *parts) -> str:
        """The Meshcat path ``prefix/parts...``."""
        return "/".join((self._prefix,) + tuple(str(p) for p in parts))

    @property
    def cloud_z(self) -> float:
        """Height of the belief cloud above the world origin (m)."""
        return self._cloud_z

    @property
    def tick_length(self) -> float:
        """Length of a cell's theta tick (m)."""
        return self._tick

    # ----------------------------------------------------------------------------------------- events
    def _initialize(self, context):
        self._meshcat.Delete(self._prefix)
        self._layers = {name: _Layer() for name in ("belief", "contacts", "text")}
        self._last_result = None
        self._meshcat.SetTriangleMesh(self.path("map_ghost"), self._vertices, self._faces, Rgba(*GHOST_RGBA))
        return self._publish(context)

    def _publish(self, context):
        t = context.get_time()
        meshcat = self._meshcat
        meshcat.SetTransform(self.path("map_ghost"), self._map_port.Eval(context), t)

        updates = int(self._updated_port.Eval(context)[0]) + 1      # results folded in so far
        self._show("belief", updates, f"update_{updates}",
                   lambda path: self._draw_cloud(path, self._belief_port.Eval(context)), t)

        self._capture_result(context)
        if self._last_result is not None:
            last = self._last_result
            self._show("contacts", last.request_id, f"action_{last.request_id}",
                       lambda path: self._draw_contacts(path, last.observation), t)

        log = self._log_port.Eval(context) if self._log_port.HasValue(context) else None
        lines = status_lines(log, updates, self._belief_port.Eval(context))
        self._show("text", tuple(lines), None, lambda path: self._draw_text(path, lines), t)
        return EventStatus.Succeeded()

    def _capture_result(self, context):
        """Keep the latest result that has an observation (its contacts are drawn at the next publish)."""
        result = self._result_port.Eval(context)
        if result is not None and result.observation is not None:
            self._last_result = result
        return EventStatus.Succeeded()

    # ---------------------------------------------------------------------------------------- layers
    def _show(self, layer: str, key, name: str | None, draw, t: float):
        """Make the element showing ``key`` the visible one of ``layer``, drawing it the first time at
        ``layer/name`` (``name`` None: a running count), and key its visibility into the recording."""
        state = self._layers[layer]
        meshcat = self._meshcat
        if state.key != key or state.path is None:
            path = self.path(layer, name if name is not None else state.count)
            draw(path)
            meshcat.SetProperty(path, "visible", False, 0.0)       # hidden in a replay before it existed
            if state.path is not None and state.path != path:
                meshcat.SetProperty(state.path, "visible", False, t)
            state.key, state.path = key, path
            state.count += 1
        meshcat.SetProperty(state.path, "visible", True, t)

    # --------------------------------------------------------------------------------------- drawing
    def _draw_cloud(self, path: str, belief: Belief):
        tails, heads, rgb, _ = cloud_geometry(belief, self._cloud_z, self._tick, self._max_cells, self._range)
        cloud = PointCloud(heads.shape[1], Fields(BaseField.kXYZs | BaseField.kRGBs))
        cloud.mutable_xyzs()[:] = heads.astype(np.float32)
        cloud.mutable_rgbs()[:] = np.round(rgb.T * 255).astype(np.uint8)
        self._meshcat.SetObject(path + "/heads", cloud, point_size=self._point_size)
        self._meshcat.SetLineSegments(path + "/ticks", tails, heads, 1.0, Rgba(*TICK_RGBA))

    def _draw_contacts(self, path: str, observation):
        meshcat = self._meshcat
        meshcat.SetProperty(path, "visible", True)    # a group node even when there is no contact
        for aspect in observation.aspects:
            for contact in aspect.contacts:
                n = np.asarray(contact.n_W, dtype=float)
                if not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-9:
                    continue
                n = n / np.linalg.norm(n)
                length = arrow_length(contact.force)
                rgba = Rgba(*(FINGERTIP_RGBA if contact.kind == "fingertip_ft" else PAD_RGBA))
                R = _rotation_z_to(n)
                arrow = f"{path}/{aspect.name}_{contact.sensor}"
                p = np.asarray(contact.p_W, dtype=float)
                # The head's apex at the contact point, opening along +n (out of the object, toward the tail).
                meshcat.SetObject(arrow + "/head", MeshcatCone(ARROW_HEAD_M, 2 * ARROW_RADIUS_M,
                                                               2 * ARROW_RADIUS_M), rgba)
                meshcat.SetTransform(arrow + "/head", RigidTransform(R, p))
                shaft = max(length - ARROW_HEAD_M, 1e-3)
                meshcat.SetObject(arrow + "/shaft", Cylinder(ARROW_RADIUS_M, shaft), rgba)
                meshcat.SetTransform(arrow + "/shaft", RigidTransform(R, p + (ARROW_HEAD_M + shaft / 2) * n))

    def _draw_text(self, path: str, lines: list[str]):
        start, end = text_segments(lines, self._text_height)
        if start.shape[1] == 0:
            return
        X = self._text_X_WT.GetAsMatrix4()
        start_W = X[:3, :3] @ start + X[:3, 3:4]
        end_W = X[:3, :3] @ end + X[:3, 3:4]
        self._meshcat.SetLineSegments(path, start_W, end_W, 2.0, Rgba(*TEXT_RGBA))


def status_lines(log, updates: int, belief: Belief) -> list[str]:
    """The text shown: the current decision (step, WRT, probe or grasp), its risk, the actions so far, and
    the belief's MAP probability; without a log only the belief's numbers."""
    lines = []
    if log is not None and log.steps:
        step = log.steps[-1]
        kind = "GRASP" if step.final else "PROBE"
        lines.append(f"ACTION {executed_actions(log.steps)}: {step.wrt} ({kind})")
        lines.append(f"RISK {step.risk:.3f}")
        if log.done:
            lines.append(f"DONE: {log.status}")
    lines.append(f"UPDATES {updates}  MAP P {belief.p.max():.3f}")
    return lines

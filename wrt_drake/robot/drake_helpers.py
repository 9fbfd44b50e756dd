"""pydrake helpers for the Barrett models (the numpy side lives in :mod:`.barrett`).

* :func:`make_parser` -- a Parser that resolves ``package://wrt_drake_models/...``.
* :func:`add_bhand`, :func:`add_wam`, :func:`add_hand_gantry` -- load one model each.
* :func:`set_pd_gains` -- put Drake's implicit PD gains on a model instance's actuators.
* :func:`desired_state` -- build the ``[q_d, v_d]`` vector for a desired-state input port.
* :func:`sensor_geometry_map` -- {GeometryId: TactileSensor} for a hand instance.

Drake note: ``SceneGraphInspector.GetName(id)`` returns geometry names scoped by the model
instance ("bhand::f1_tip_ft"); :func:`geometry_local_name` strips the scope.
"""

from __future__ import annotations

from pydrake.geometry import GeometryId, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PdControllerGains

from . import barrett as B


def make_parser(plant: MultibodyPlant, prefix: str = "") -> Parser:
    """A Parser for ``plant`` whose package map knows ``wrt_drake_models``."""
    parser = Parser(plant, prefix) if prefix else Parser(plant)
    if not parser.package_map().Contains(B.MODELS_PACKAGE):
        parser.package_map().AddPackageXml(str(B.model_path("package.xml")))
    return parser


def _add(plant: MultibodyPlant, file: str, parser: Parser | None) -> ModelInstanceIndex:
    parser = parser or make_parser(plant)
    (instance,) = parser.AddModels(url=f"package://{B.MODELS_PACKAGE}/{file}")
    return instance


def add_bhand(plant: MultibodyPlant, parser: Parser | None = None) -> ModelInstanceIndex:
    """Load ``models/bhand.sdf`` (not welded)."""
    return _add(plant, "bhand.sdf", parser)


def add_wam(plant: MultibodyPlant, X_WB: RigidTransform | None = None,
            parser: Parser | None = None) -> ModelInstanceIndex:
    """Load ``models/wam7.sdf`` and weld ``wam_base`` to world at ``X_WB`` (default identity)."""
    wam = _add(plant, "wam7.sdf", parser)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("wam_base", wam),
                     X_WB or RigidTransform())
    return wam


def add_hand_gantry(plant: MultibodyPlant, parser: Parser | None = None) -> ModelInstanceIndex:
    """Load ``models/hand_gantry.sdf`` and weld ``gantry_root`` to world at identity."""
    g = _add(plant, "hand_gantry.sdf", parser)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("gantry_root", g))
    return g


def weld_hand(plant: MultibodyPlant, hand: ModelInstanceIndex, frame) -> None:
    """Weld the hand frame H (``bhand_palm``) to ``frame`` (e.g. ``wam_hand_mount`` or
    ``gantry_end``) at identity."""
    plant.WeldFrames(frame, plant.GetFrameByName(B.HAND_PALM_BODY, hand))


def set_pd_gains(plant: MultibodyPlant, instance: ModelInstanceIndex,
                 gains: dict[str, tuple[float, float]]) -> None:
    """Set implicit PD gains (kp, kd) by joint name on every actuator of ``instance``.

    Needs a discrete plant with the SAP solver; call before ``Finalize``. Every actuator of
    the instance must get gains (Drake requires all-or-none per instance).
    """
    for act in _actuators(plant, instance):
        kp, kd = gains[act.joint().name()]
        act.set_controller_gains(PdControllerGains(p=kp, d=kd))


def _actuators(plant: MultibodyPlant, instance: ModelInstanceIndex) -> list:
    """The instance's joint actuators in index order. (Drake surprise: before Finalize,
    ``plant.GetJointActuatorIndices(instance)`` silently returns an empty list, so filter the
    plant-wide list instead.)"""
    acts = (plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices())
    return [a for a in acts if a.model_instance() == instance]


def actuated_joint_names(plant: MultibodyPlant, instance: ModelInstanceIndex) -> list[str]:
    """Joint names in the order of the instance's desired-state / actuation input ports."""
    return [a.joint().name() for a in _actuators(plant, instance)]


def desired_state(plant: MultibodyPlant, instance: ModelInstanceIndex,
                  q_d: dict[str, float], v_d: dict[str, float] | None = None):
    """``[q_d, v_d]`` for ``plant.get_desired_state_input_port(instance)``; missing -> 0."""
    import numpy as np

    names = actuated_joint_names(plant, instance)
    v_d = v_d or {}
    return np.array([q_d.get(n, 0.0) for n in names] + [v_d.get(n, 0.0) for n in names])


def geometry_local_name(name: str) -> str:
    """Strip the model-instance scope Drake adds to geometry names ("bhand::x" -> "x")."""
    return name.rsplit("::", 1)[-1]


def sensor_geometry_map(plant: MultibodyPlant, scene_graph: SceneGraph,
                        hand: ModelInstanceIndex) -> dict[GeometryId, B.TactileSensor]:
    """{collision GeometryId: TactileSensor} for every sensed geometry of ``hand``.

    Geometries not in the map (the ``unsensed_*`` ones) have no sensor. Raises KeyError if a
    geometry named in :data:`barrett.SENSORS` is missing from the plant.
    """
    inspector = scene_graph.model_inspector()
    out: dict[GeometryId, B.TactileSensor] = {}
    for sensor in B.SENSORS:
        body = plant.GetBodyByName(sensor.body, hand)
        by_name = {geometry_local_name(inspector.GetName(g)): g
                   for g in plant.GetCollisionGeometriesForBody(body)}
        for g in sensor.geometry:
            if g not in by_name:
                raise KeyError(f"collision geometry {g!r} not found on body {sensor.body!r}")
            out[by_name[g]] = sensor
    return out

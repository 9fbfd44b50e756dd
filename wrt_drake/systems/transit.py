"""Collision-free transits of the WAM between WRTs: the arm and the hand kept clear of the table and the object.

A *transit* is an unguarded move of the arm in joint space: from the start configuration to a WRT's first
waypoint, back to the start when there is no executed path to reverse, and the withdraw after a
re-orientation. A WRT's own guarded segments (its first waypoint to its last) are not transits: they touch the
object on purpose, and the estimator assumes they sweep exactly the straight Cartesian lines of the WRT, so
they are never planned or checked here.

The scene (:class:`TransitPlanner`, built once per object and reused: the object's pose and the hand's
joints enter through the configuration, never by rebuilding) is a Drake ``RobotDiagram``: the WAM with the
BarrettHand at its flange and its base at ``X_WB``, the table (:data:`~wrt_drake.scenario.TABLE_SIZE_M`, top
face at ``z = 0``) and the object's own model (:func:`~wrt_drake.objects.sdformat.object_sdf`) on a free
body. A ``SceneGraphCollisionChecker`` over it calls a configuration *clear* when every robot geometry is at
least :data:`TRANSIT_MARGIN_M` from the table and from the object at the assumed pose ``X_WO``, with the
hand's joints held at the scene's hand command (:class:`~wrt_drake.task.execution_machine.TransitScene`).
An edge ``q_a -> q_b`` is the straight joint line ``q(s) = (1 - s) q_a + s q_b``, clear when every sample
at most :data:`EDGE_STEP_RAD` apart (joint-space distance) is. Pairs that never matter are filtered: the
robot with itself (as in the simulated station) and the environment (table, WAM base, object) with itself.

:meth:`TransitPlanner.transit` returns, for ``q_from -> q_to``:

1. the *lead-out*, when ``q_from`` is not clear (the hand beside the object it just let go of): the hand
   rises straight up in steps of :data:`RISE_STEP_M`, no sample deeper in anything than where it began,
   until clear (at most :data:`MAX_RISE_M`); this rise is the one part of a transit inside the margin;
2. the straight joint line to ``q_to`` when its edge is clear (the same samples as the unchecked transit);
3. else a path through via configurations, each found by ``InverseKinematics`` with
   ``AddMinimumDistanceLowerBoundConstraint(TRANSIT_MARGIN_M + VIA_EXTRA_CLEARANCE_M)`` at a clearance
   height ``z_via = max(z_from, z_to, z_top) + h`` for ``h`` in :data:`VIA_HEIGHTS_M` (``z_top``: the top of
   the object at ``X_WO``): the hand over the target, over the start, over both, over the midpoint, or over
   all three (:meth:`TransitPlanner.via_routes`); every edge checked;
4. else :class:`~wrt_drake.systems.kinematics.Unreachable`, saying that no collision-free transit was found.

A transit to the start configuration's hand pose ends at the start configuration itself. ``q_to`` must be
clear (WRTs are written with stand-offs): when it is not, a clear IK solution for the
same hand pose is sought near it (the hand where the WRT puts it, the arm's links moved off the table or
the object), else the transit is :class:`~wrt_drake.systems.kinematics.Unreachable`.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Box, CollisionFilterDeclaration, GeometrySet, ProximityProperties
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.planning import CollisionCheckerParams, RobotDiagramBuilder, SceneGraphCollisionChecker
from pydrake.solvers import Solve

from wrt_drake.poses import rotation_angle
from wrt_drake.objects.geometry import ObjectGeometry, object_geometry
from wrt_drake.objects.sdformat import object_sdf
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.scenario import TABLE_CENTRE_XY_M, TABLE_SIZE_M
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable
from wrt_drake.systems.wam_kinematics import constrain_hand_pose
from wrt_drake.task.execution_machine import TransitScene

TRANSIT_MARGIN_M = 0.05
"""Padding between every robot geometry and the table or the object during a transit (m)."""

VIA_EXTRA_CLEARANCE_M = 0.01
"""A via configuration is solved this much further from everything than the margin (m), so that the edges
leaving it start clear of the margin by more than the checker's sampling error."""

VIA_INFLUENCE_M = 0.05
"""Distance beyond the via bound within which the IK's minimum-distance constraint sees a pair (m)."""

VIA_HEIGHTS_M = (0.10, 0.20, 0.30)
"""Heights above the highest of the two hand positions and the object's top at which vias are sought (m)."""

VIA_POSITION_TOLERANCE_M = 0.01
"""How far a via's hand position may be from the raised pose (m)."""

VIA_ORIENTATION_TOLERANCE_RAD = 0.05
"""How far a via's hand orientation may be from the target's (rad)."""

EDGE_STEP_RAD = 0.02
"""Largest joint-space step (Euclidean norm, rad) between two checked samples of an edge; at the hand, about
a metre from the shoulder, this is about 2 cm, the margin."""

PATH_STEP_RAD = 0.05
"""Largest step of any joint between two samples of a returned path (rad), as in the unchecked transit."""

START_POSE_TOLERANCE_M = 0.005
"""A transit target this close to the start configuration's hand position (m) and ... """

START_POSE_TOLERANCE_RAD = 0.03
"""... orientation (rad) is the start pose (a few times the IK's tolerances): the transit ends at the start
configuration itself."""

RISE_STEP_M = 0.01
"""Step of the lead-out's straight rise (m)."""

MAX_RISE_M = 0.30
"""Highest the lead-out rises looking for a clear configuration (m)."""

RISE_PENETRATION_TOLERANCE_M = 0.001
"""How much deeper than where it began a sample of the lead-out may be (m): numerical slack, not a licence."""

MAX_RISE_JOINT_STEP_RAD = 0.35
"""Largest joint change between two samples of the lead-out (rad): more is an IK branch switch."""


def straight_joint_line(q_a: np.ndarray, q_b: np.ndarray, step: float = PATH_STEP_RAD) -> np.ndarray:
    """Samples ``q_a + (q_b - q_a) k / n``, ``k = 0..n``, ``n = max(1, ceil(max_j |q_bj - q_aj| / step))``:
    the straight joint line with no joint moving more than ``step`` between samples."""
    q_a, q_b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
    steps = max(1, int(np.ceil(np.max(np.abs(q_b - q_a)) / step)))
    return np.stack([q_a + (q_b - q_a) * k / steps for k in range(steps + 1)])


def object_top_z(geometry: ObjectGeometry, X_WO: np.ndarray) -> float:
    """Height (m) of the highest corner of the object's bounding box at pose ``X_WO``."""
    lo, hi = geometry.bounds
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    return float(np.max((np.asarray(X_WO) @ corners.T)[2]))


class TransitPlanner:
    """Collision-checked transits for ``kinematics`` (a 7-DOF WAM, base ``kinematics.X_WB``) near one object.

    Built once per object (0.15 to 0.45 s measured); :meth:`transit` and :meth:`is_clear` take the
    object's assumed pose and the hand's command per call (a :class:`TransitScene`)."""

    def __init__(self, kinematics: ArmKinematics, object_spec: ObjectSpec, margin_m: float = TRANSIT_MARGIN_M,
                 geometry: ObjectGeometry | None = None):
        self._kin = kinematics
        self.margin_m = float(margin_m)
        self.geometry = geometry or object_geometry(object_spec)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant, parser = builder.plant(), builder.parser()
        arm = parser.AddModels(str(barrett.model_path("wam7.sdf")))[0]
        hand = parser.AddModels(str(barrett.model_path("bhand.sdf")))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("wam_base", arm),
                         RigidTransform(np.asarray(kinematics.X_WB, dtype=float)))
        plant.WeldFrames(plant.GetFrameByName("wam_hand_mount", arm),
                         plant.GetFrameByName(barrett.HAND_PALM_BODY, hand))
        obj = parser.AddModelsFromString(object_sdf(object_spec, self.geometry), "sdf")[0]
        X_WT = RigidTransform([TABLE_CENTRE_XY_M[0], TABLE_CENTRE_XY_M[1], -TABLE_SIZE_M[2] / 2])
        table = plant.RegisterCollisionGeometry(plant.world_body(), X_WT, Box(*TABLE_SIZE_M), "table",
                                                ProximityProperties())
        plant.Finalize()
        base = plant.GetBodyByName("wam_base", arm)
        self._object_body = plant.GetBodyByName("object", obj)

        def geometries(bodies):
            return [g for body in bodies for g in plant.GetCollisionGeometriesForBody(body)]

        robot_bodies = [plant.get_body(i) for instance in (arm, hand) for i in plant.GetBodyIndices(instance)
                        if plant.get_body(i) is not base]
        environment = [table] + geometries([base, self._object_body])
        filters = builder.scene_graph().collision_filter_manager()
        filters.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(geometries(robot_bodies))))
        filters.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(environment)))
        self.checker = SceneGraphCollisionChecker(CollisionCheckerParams(
            model=builder.Build(), robot_model_instances=[arm, hand], edge_step_size=EDGE_STEP_RAD,
            env_collision_padding=self.margin_m, self_collision_padding=0.0))
        self._plant = self.checker.plant()
        self._diagram_context = self.checker.model().CreateDefaultContext()
        self._plant_context = self._plant.GetMyMutableContextFromRoot(self._diagram_context)
        self._palm = self._plant.GetFrameByName(barrett.HAND_PALM_BODY, hand)
        self._arm_slots = np.array([self._plant.GetJointByName(n, arm).position_start()
                                    for n in barrett.WAM_JOINT_NAMES])
        self._hand_slots = np.array([self._plant.GetJointByName(n, hand).position_start()
                                     for n in hand_layout.JOINT_NAMES])

    # ----------------------------------------------------------------------------------- configurations
    def full_configuration(self, q_arm: np.ndarray, scene: TransitScene) -> np.ndarray:
        """The checker's configuration: the arm at ``q_arm``, the hand's joints at the scene's command
        (:func:`~wrt_drake.robot.hand_layout.expand_command`), the object's free body at ``scene.X_WO``."""
        self._plant.SetFreeBodyPose(self._plant_context, self._object_body, RigidTransform(np.asarray(scene.X_WO)))
        q = self._plant.GetPositions(self._plant_context).copy()
        q[self._hand_slots] = hand_layout.expand_command(np.asarray(scene.hand_command, dtype=float))
        q[self._arm_slots] = q_arm
        return q

    def is_clear(self, q_arm: np.ndarray, scene: TransitScene) -> bool:
        """Whether every robot geometry is at least the margin from the table and the object."""
        return bool(self.checker.CheckConfigCollisionFree(self.full_configuration(q_arm, scene)))

    def clearance(self, q_arm: np.ndarray, scene: TransitScene) -> float:
        """The smallest distance (m; negative when penetrating) between a robot geometry and the table or
        the object, among pairs closer than twice the margin (``inf`` when none is)."""
        report = self.checker.CalcRobotClearance(self.full_configuration(q_arm, scene), 2 * self.margin_m)
        distances = report.distances()
        return float(np.min(distances)) if len(distances) else float("inf")

    def is_edge_clear(self, q_a: np.ndarray, q_b: np.ndarray, scene: TransitScene) -> bool:
        """Whether the straight joint line ``q_a -> q_b`` is clear at every checked sample."""
        return bool(self.checker.CheckEdgeCollisionFree(self.full_configuration(q_a, scene),
                                                        self.full_configuration(q_b, scene)))

    def is_path_clear(self, q_path: np.ndarray, scene: TransitScene) -> bool:
        """Whether every edge between consecutive samples of ``q_path`` is clear."""
        return all(self.is_edge_clear(a, b, scene) for a, b in zip(q_path[:-1], q_path[1:]))

    # --------------------------------------------------------------------------------------------- IK
    def solve_clear(self, X_WH: np.ndarray, q_near: np.ndarray, scene: TransitScene,
                    position_tolerance_m: float = 1e-3,
                    orientation_tolerance_rad: float = 0.01) -> np.ndarray | None:
        """Arm joints putting the hand at ``X_WH`` (within the tolerances) with every robot geometry at least
        ``margin + VIA_EXTRA_CLEARANCE_M`` from the table and the object, nearest ``q_near``
        (``min |q - q_near|^2``); None when the solver finds none or the result is not clear."""
        q_seed = self.full_configuration(q_near, scene)
        self._plant.SetPositions(self._plant_context, q_seed)
        ik = InverseKinematics(self._plant, self._plant_context, with_joint_limits=True)
        constrain_hand_pose(ik, self._plant, self._palm, X_WH, position_tolerance_m, orientation_tolerance_rad)
        ik.AddMinimumDistanceLowerBoundConstraint(self.margin_m + VIA_EXTRA_CLEARANCE_M, VIA_INFLUENCE_M)
        program, q_vars = ik.get_mutable_prog(), ik.q()
        fixed = np.setdiff1d(np.arange(len(q_seed)), self._arm_slots)
        program.AddBoundingBoxConstraint(q_seed[fixed], q_seed[fixed], q_vars[fixed])
        program.AddQuadraticErrorCost(np.eye(7), q_seed[self._arm_slots], q_vars[self._arm_slots])
        result = Solve(program, q_seed)
        if not result.is_success():
            return None
        q = np.clip(result.GetSolution(q_vars)[self._arm_slots], self._kin.q_lower, self._kin.q_upper)
        return q if self.is_clear(q, scene) else None

    def _via(self, X_WH: np.ndarray, p_W: np.ndarray, q_near: np.ndarray, scene: TransitScene,
             orientation_tolerance_rad: float = VIA_ORIENTATION_TOLERANCE_RAD) -> np.ndarray | None:
        """A clear configuration with the hand at position ``p_W`` and ``X_WH``'s orientation (within
        ``orientation_tolerance_rad``), solved near ``q_near``."""
        X_via = np.asarray(X_WH, dtype=float).copy()
        X_via[:3, 3] = p_W
        return self.solve_clear(X_via, q_near, scene, VIA_POSITION_TOLERANCE_M, orientation_tolerance_rad)

    # ------------------------------------------------------------------------------------------ transit
    def lead_out(self, q_from: np.ndarray, scene: TransitScene) -> np.ndarray:
        """``[q_from]`` when it is clear; else the straight rise of the hand (steps of :data:`RISE_STEP_M`,
        each IK seeded by the last) up to the first clear sample, no sample deeper in the object or the
        table than ``q_from`` is (``clearance >= min(clearance(q_from), 0) -``
        :data:`RISE_PENETRATION_TOLERANCE_M`). Raises :class:`Unreachable` when the rise would push in
        deeper, switches IK branch, or finds nothing clear below :data:`MAX_RISE_M`."""
        q_from = np.asarray(q_from, dtype=float)
        path = [q_from]
        if self.is_clear(q_from, scene):
            return np.stack(path)
        X_WH = self._kin.hand_pose(q_from).copy()
        deepest = min(self.clearance(q_from, scene), 0.0) - RISE_PENETRATION_TOLERANCE_M
        for _ in range(int(round(MAX_RISE_M / RISE_STEP_M))):
            X_WH[2, 3] += RISE_STEP_M
            q = self._kin.solve(X_WH, path[-1])
            if q is None or np.max(np.abs(q - path[-1])) > MAX_RISE_JOINT_STEP_RAD:
                raise Unreachable(f"the hand cannot rise straight up from {np.round(X_WH[:3, 3], 3).tolist()} "
                                  "to get clear of the object")
            if self.clearance(q, scene) < deepest:
                raise Unreachable("rising straight up, the arm would push into the object or the table at "
                                  f"hand position {np.round(X_WH[:3, 3], 3).tolist()}")
            path.append(q)
            if self.is_clear(q, scene):
                return np.stack(path)
        raise Unreachable(f"the hand found no configuration {self.margin_m * 100:.0f} cm clear of the object "
                          f"and the table within {MAX_RISE_M:.2f} m straight above where it is")

    def clear_target(self, q_to: np.ndarray, scene: TransitScene) -> np.ndarray:
        """``q_to`` when it is clear, else a clear IK solution for the same hand pose near it; raises
        :class:`Unreachable` when there is none."""
        q_to = np.asarray(q_to, dtype=float)
        if self.is_clear(q_to, scene):
            return q_to
        X_WH = self._kin.hand_pose(q_to)
        q = self.solve_clear(X_WH, q_to, scene)
        if q is None:
            raise Unreachable(f"the hand pose at {np.round(X_WH[:3, 3], 3).tolist()} cannot be reached with the "
                              f"arm and the hand {self.margin_m * 100:.0f} cm clear of the object and the table")
        return q

    def _start_if_start_pose(self, q_to: np.ndarray) -> np.ndarray:
        """``kinematics.q_start`` when ``q_to`` puts the hand where the start configuration does (within
        :data:`START_POSE_TOLERANCE_M` and :data:`START_POSE_TOLERANCE_RAD`), else ``q_to``: a transit
        back to the start pose ends at the start configuration itself, not at another IK solution for the
        same pose that the executor would then leave with an unplanned jump when it commands the start
        configuration."""
        X_to, X_start = self._kin.hand_pose(q_to), self._kin.hand_pose(self._kin.q_start)
        same = (np.linalg.norm(X_to[:3, 3] - X_start[:3, 3]) < START_POSE_TOLERANCE_M
                and rotation_angle(X_to[:3, :3].T @ X_start[:3, :3]) < START_POSE_TOLERANCE_RAD)
        return np.asarray(self._kin.q_start, dtype=float) if same else q_to

    def via_routes(self, q_from: np.ndarray, q_to: np.ndarray, scene: TransitScene):
        """The candidate node lists ``[q_from, vias..., q_to]``, the straight line first, then for each
        height ``h`` of :data:`VIA_HEIGHTS_M` (``z_via = max(z_from, z_to, z_top) + h``): over the target
        (its hand pose raised to ``z_via``, solved near ``q_to``), over the start (solved near ``q_from``),
        over both, over the midpoint of the two hand positions (any hand orientation, solved near ``q_to``),
        and over all three. Each via is solved only when a route needs it."""
        yield [q_from, q_to]
        X_from, X_to = self._kin.hand_pose(q_from), self._kin.hand_pose(q_to)
        z_top = object_top_z(self.geometry, scene.X_WO)
        for height in VIA_HEIGHTS_M:
            z_via = max(X_from[2, 3], X_to[2, 3], z_top) + height
            above_to = self._via(X_to, [X_to[0, 3], X_to[1, 3], z_via], q_to, scene)
            if above_to is not None:
                yield [q_from, above_to, q_to]
            above_from = self._via(X_from, [X_from[0, 3], X_from[1, 3], z_via], q_from, scene)
            if above_from is not None:
                yield [q_from, above_from, q_to]
                if above_to is not None:
                    yield [q_from, above_from, above_to, q_to]
            middle = 0.5 * (X_from[:3, 3] + X_to[:3, 3])
            above_middle = self._via(X_to, [middle[0], middle[1], z_via], q_to, scene, np.pi)
            if above_middle is not None:
                yield [q_from, above_middle, q_to]
                if above_from is not None and above_to is not None:
                    yield [q_from, above_from, above_middle, above_to, q_to]

    def transit(self, q_from: np.ndarray, q_to: np.ndarray, scene: TransitScene) -> np.ndarray:
        """A dense joint path from ``q_from`` that ends at a clear configuration for ``q_to``'s hand pose
        (``q_to`` itself when it is clear; the start configuration for the start pose), every edge clear
        of the table and the object by the margin except the lead-out's rise (see the module docstring).
        Raises :class:`Unreachable`."""
        lead = self.lead_out(q_from, scene)
        target = self.clear_target(self._start_if_start_pose(q_to), scene)
        for nodes in self.via_routes(lead[-1], target, scene):
            if all(self.is_edge_clear(a, b, scene) for a, b in zip(nodes[:-1], nodes[1:])):
                legs = [straight_joint_line(a, b) for a, b in zip(nodes[:-1], nodes[1:])]
                path = np.concatenate([lead] + [leg[1:] for leg in legs])
                if len(lead) > 1 or len(nodes) > 2 or target is not q_to:
                    path[-1] = target   # exactly, not the interpolation's rounding of it
                return path
        X_to = self._kin.hand_pose(target)[:3, 3]
        raise Unreachable(f"no collision-free transit was found to hand position {np.round(X_to, 3).tolist()}: "
                          f"the straight joint line and every route over the object ({len(VIA_HEIGHTS_M)} "
                          f"heights) pass within {self.margin_m * 100:.0f} cm of the object or the table")

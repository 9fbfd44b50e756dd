"""WAM kinematics: forward kinematics from the DH chain, inverse kinematics by damped least squares with Drake's
InverseKinematics as the fallback, and a cache of both.

:meth:`WamKinematics.solve` asks for the hand frame H at a target pose (position within 1 mm, orientation within
0.01 rad), near a seed (the previous sample of a path, or a seed of the start configuration):

1. the cache: the answer already computed in this process for this base pose, target and seed (exactly the
   same floats, so a cached answer is the one a fresh solve would give, whatever ran before);
2. if the seed puts H near the target (within ``NEAR_POSITION_M`` and ``NEAR_ANGLE_RAD``, as the previous
   sample of a densely sampled path does): :func:`wrt_drake.robot.wam_ik.solve_dls` from the seed (numpy;
   converges to 1e-6 m / 1e-6 rad);
3. otherwise, or if that does not converge: Drake's ``InverseKinematics`` on a kinematics-only MultibodyPlant
   (WAM + hand welded at the flange, base at ``X_WB``, the same model files the station simulates), with the
   cost ``|q - q_seed|^2`` (the solution of least joint motion) and the model's joint limits. From a far seed
   the local steps of least squares can end on another branch of the arm's redundancy than the solution of
   least joint motion (they did for the start configuration), so far seeds go to the optimiser.

:meth:`WamKinematics.solve_anywhere` (the base class's search from ``q_near``, ``q_start`` and seeded-random
seeds) tries the random seeds by least squares alone: when ``q_near`` and ``q_start`` fail the target is most
often out of reach, and the optimiser's failures from twelve more seeds cost about 9 ms each.

The cache (and the fallback solver) is shared by every :class:`WamKinematics` of the process (the station's and the decision procedure's
reachability checks ask for the same poses) and bounded to ``CACHE_SIZE`` entries, least recently used first out.
It is not locked: a process runs one episode at a time (the campaign's workers are processes, one thread each).

With a :class:`~wrt_drake.systems.transit.TransitPlanner` attached (``transit_planner``), a ``plan`` given a
``scene`` keeps the transit to the first waypoint clear of the table and the object
(:meth:`WamKinematics.transit_path`); without one, or without a scene, it is the straight joint line.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from wrt_drake.robot import barrett
from wrt_drake.robot.wam_ik import WamChain, pose_error, solve_dls
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable

POSITION_TOLERANCE_M = 1e-3
ORIENTATION_TOLERANCE_RAD = 0.01
#: Seeds tried for the start configuration: the home pose and a few elbow-up reaching poses.
START_SEEDS = (
    np.array([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]),
    np.array([0.0, 0.3, 0.0, 2.2, 0.0, -0.9, 0.0]),
    barrett.WAM_HOME_Q,
)
#: A seed whose hand pose is this near the target (m, rad) is solved by damped least squares first.
NEAR_POSITION_M = 0.05
NEAR_ANGLE_RAD = 0.25
#: Entries the IK cache keeps (about 0.5 kB each; a WAM episode asks about 4,000 questions).
CACHE_SIZE = 50_000

_IK_CACHE: OrderedDict = OrderedDict()
_DRAKE_IK: dict[bytes, "DrakeWamIk"] = {}   # the fallback solver per base pose


def constrain_hand_pose(ik: InverseKinematics, plant, palm_frame, X_WH: np.ndarray, position_tolerance_m: float,
                        orientation_tolerance_rad: float) -> None:
    """Constrain ``ik`` to put the hand frame H (``palm_frame``) at ``X_WH``: its origin within
    ``position_tolerance_m`` of ``p_WH`` on each axis, its rotation within ``orientation_tolerance_rad`` of
    ``R_WH``."""
    target = RigidTransform(np.asarray(X_WH))
    p = target.translation()
    ik.AddPositionConstraint(palm_frame, np.zeros(3), plant.world_frame(),
                             p - position_tolerance_m, p + position_tolerance_m)
    ik.AddOrientationConstraint(palm_frame, RotationMatrix(), plant.world_frame(), target.rotation(),
                                orientation_tolerance_rad)


def clear_ik_cache():
    """Forget every cached IK answer (for benchmarks that time the solves themselves)."""
    _IK_CACHE.clear()


class DrakeWamIk:
    """Drake's ``InverseKinematics`` for the WAM carrying the hand, base at ``X_WB`` (the fallback solver)."""

    def __init__(self, X_WB: np.ndarray, q_lower: np.ndarray, q_upper: np.ndarray):
        self._plant = MultibodyPlant(0.0)
        parser = Parser(self._plant)
        arm = parser.AddModels(str(barrett.model_path("wam7.sdf")))[0]
        hand = parser.AddModels(str(barrett.model_path("bhand.sdf")))[0]
        self._plant.WeldFrames(self._plant.world_frame(), self._plant.GetFrameByName("wam_base", arm),
                               RigidTransform(np.asarray(X_WB, dtype=float)))
        self._plant.WeldFrames(self._plant.GetFrameByName("wam_hand_mount", arm),
                               self._plant.GetFrameByName(barrett.HAND_PALM_BODY, hand))
        self._plant.Finalize()
        self._context = self._plant.CreateDefaultContext()
        self._palm = self._plant.GetFrameByName(barrett.HAND_PALM_BODY, hand)
        self._arm_q_start = min(self._plant.GetJointByName(n, arm).position_start() for n in barrett.WAM_JOINT_NAMES)
        self._nq = self._plant.num_positions()
        self._q_lower, self._q_upper = q_lower, q_upper

    def _full(self, q_arm: np.ndarray) -> np.ndarray:
        q = np.zeros(self._nq)
        q[self._arm_q_start:self._arm_q_start + 7] = q_arm
        return q

    def hand_pose(self, q_arm: np.ndarray) -> np.ndarray:
        """``X_WH`` of the palm frame from Drake's own forward kinematics of the model."""
        self._plant.SetPositions(self._context, self._full(np.asarray(q_arm, dtype=float)))
        return self._plant.CalcRelativeTransform(self._context, self._plant.world_frame(),
                                                 self._palm).GetAsMatrix4()

    def _near(self, X_WH: np.ndarray, q_seed: np.ndarray) -> bool:
        error = pose_error(X_WH, self._chain.hand_pose(q_seed))
        return bool(np.linalg.norm(error[:3]) <= NEAR_POSITION_M and np.linalg.norm(error[3:]) <= NEAR_ANGLE_RAD)

    def solve(self, X_WH: np.ndarray, q_seed: np.ndarray) -> np.ndarray | None:
        """Joint angles putting H at ``X_WH`` within the tolerances, of least ``|q - q_seed|``; None when the
        optimiser finds no solution."""
        ik = InverseKinematics(self._plant, self._context, with_joint_limits=True)
        constrain_hand_pose(ik, self._plant, self._palm, X_WH, POSITION_TOLERANCE_M, ORIENTATION_TOLERANCE_RAD)
        q_vars = ik.q()
        program = ik.get_mutable_prog()
        seed_full = self._full(np.asarray(q_seed, dtype=float))
        hand_slice = [i for i in range(self._nq) if not self._arm_q_start <= i < self._arm_q_start + 7]
        for i in hand_slice:
            program.AddBoundingBoxConstraint(0.0, 0.0, q_vars[i])
        arm_vars = q_vars[self._arm_q_start:self._arm_q_start + 7]
        program.AddQuadraticErrorCost(np.eye(7), seed_full[self._arm_q_start:self._arm_q_start + 7], arm_vars)
        result = Solve(program, seed_full)
        if not result.is_success():
            return None
        q = result.GetSolution(q_vars)[self._arm_q_start:self._arm_q_start + 7]
        return np.clip(q, self._q_lower, self._q_upper)


class WamKinematics(ArmKinematics):
    """The 7-DOF WAM carrying the hand; ``X_WB`` is the base pose in world."""

    #: The collision-checked transit planner (:class:`wrt_drake.systems.transit.TransitPlanner`), or None.
    transit_planner = None

    def __init__(self, X_WB: np.ndarray, X_WH_start: np.ndarray):
        self.X_WB = np.asarray(X_WB, dtype=float)
        self._chain = WamChain(self.X_WB)
        self._drake: DrakeWamIk | None = None      # built on the first fallback
        self._base_key = self.X_WB.tobytes()
        self._principal_seeds: tuple[np.ndarray, ...] | None = None   # inside solve_anywhere: q_near, q_start
        lower = np.asarray(barrett.WAM_LOWER_LIMITS, dtype=float)
        upper = np.asarray(barrett.WAM_UPPER_LIMITS, dtype=float)
        super().__init__(q_lower=lower, q_upper=upper, v_max=np.asarray(barrett.WAM_VELOCITY_LIMITS, dtype=float),
                         q_start=np.zeros(7))
        q_start = None
        for seed in START_SEEDS:
            q_start = self.solve(X_WH_start, seed)
            if q_start is not None:
                break
        if q_start is None:
            raise Unreachable(f"the WAM at base {self.X_WB[:3, 3].tolist()} cannot reach the start pose "
                              f"{np.round(X_WH_start[:3, 3], 3).tolist()}")
        self.q_start = q_start

    def transit_path(self, q_from: np.ndarray, q_first: np.ndarray, scene) -> np.ndarray:
        """The straight joint line without a planner or a scene; else the planner's collision-free transit
        (which may end at another joint solution for the first waypoint's hand pose)."""
        if scene is None or self.transit_planner is None:
            return super().transit_path(q_from, q_first, scene)
        return self.transit_planner.transit(q_from, q_first, scene)

    def hand_pose(self, q: np.ndarray) -> np.ndarray:
        """``X_WH = X_WB @ X_BH(q)`` from the DH chain (tested equal to Drake's FK of the model)."""
        return self._chain.hand_pose(np.asarray(q, dtype=float))

    @property
    def drake_ik(self) -> DrakeWamIk:
        """The fallback solver, one per base pose in the process (built when first needed: parsing the models
        takes a tenth of a second)."""
        if self._drake is None:
            if self._base_key not in _DRAKE_IK:
                _DRAKE_IK[self._base_key] = DrakeWamIk(self.X_WB, self.q_lower, self.q_upper)
            self._drake = _DRAKE_IK[self._base_key]
        return self._drake

    def _near(self, X_WH: np.ndarray, q_seed: np.ndarray) -> bool:
        error = pose_error(X_WH, self._chain.hand_pose(q_seed))
        return bool(np.linalg.norm(error[:3]) <= NEAR_POSITION_M and np.linalg.norm(error[3:]) <= NEAR_ANGLE_RAD)

    def solve(self, X_WH: np.ndarray, q_seed: np.ndarray) -> np.ndarray | None:
        """Joint angles putting H at ``X_WH``, near ``q_seed``; None when IK finds no solution (see the module
        docstring for the order: cache, damped least squares, Drake)."""
        X_WH = np.ascontiguousarray(X_WH, dtype=float)
        q_seed = np.ascontiguousarray(q_seed, dtype=float)
        local_only = self._principal_seeds is not None and not any(
            np.array_equal(q_seed, seed) for seed in self._principal_seeds)
        key = (self._base_key, X_WH.tobytes(), q_seed.tobytes(), local_only)
        if key in _IK_CACHE:
            _IK_CACHE.move_to_end(key)
            q = _IK_CACHE[key]
            return None if q is None else q.copy()
        q = None
        if local_only or self._near(X_WH, q_seed):
            q = solve_dls(self._chain, X_WH, q_seed, self.q_lower, self.q_upper)
        if q is None and not local_only:
            q = self.drake_ik.solve(X_WH, q_seed)
        _IK_CACHE[key] = None if q is None else q.copy()
        if len(_IK_CACHE) > CACHE_SIZE:
            _IK_CACHE.popitem(last=False)
        return q

    def solve_anywhere(self, X_WH: np.ndarray, q_near: np.ndarray, *args, **kwargs) -> np.ndarray | None:
        """:meth:`ArmKinematics.solve_anywhere`, its seeds other than ``q_near`` and ``q_start`` tried by least
        squares alone (see the module docstring)."""
        outer = self._principal_seeds
        self._principal_seeds = (np.asarray(q_near, dtype=float), self.q_start)
        try:
            return super().solve_anywhere(X_WH, q_near, *args, **kwargs)
        finally:
            self._principal_seeds = outer

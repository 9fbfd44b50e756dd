"""WAM kinematics: forward kinematics from the DH chain, inverse kinematics with Drake's InverseKinematics.

The IK runs on a kinematics-only MultibodyPlant (WAM + hand welded at the flange, base at ``X_WB``), the
same model files the station simulates. Each solve asks for the hand frame H at a target pose (position
within 1 mm, orientation within 0.01 rad), seeded by the previous solution, and keeps the solution with the
smallest joint motion; joint limits are the model's.

With a :class:`~wrt_drake.systems.transit.TransitPlanner` attached (``transit_planner``), a ``plan`` given a
``scene`` keeps the transit to the first waypoint clear of the table and the object
(:meth:`WamKinematics.transit_path`); without one, or without a scene, it is the straight joint line.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from wrt_drake.robot import barrett
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable

POSITION_TOLERANCE_M = 1e-3
ORIENTATION_TOLERANCE_RAD = 0.01
#: Seeds tried for the start configuration: the home pose and a few elbow-up reaching poses.
START_SEEDS = (
    np.array([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]),
    np.array([0.0, 0.3, 0.0, 2.2, 0.0, -0.9, 0.0]),
    barrett.WAM_HOME_Q,
)


class WamKinematics(ArmKinematics):
    """The 7-DOF WAM carrying the hand; ``X_WB`` is the base pose in world."""

    #: The collision-checked transit planner (:class:`wrt_drake.systems.transit.TransitPlanner`), or None.
    transit_planner = None

    def __init__(self, X_WB: np.ndarray, X_WH_start: np.ndarray):
        self.X_WB = np.asarray(X_WB, dtype=float)
        self._plant = MultibodyPlant(0.0)
        parser = Parser(self._plant)
        arm = parser.AddModels(str(barrett.model_path("wam7.sdf")))[0]
        hand = parser.AddModels(str(barrett.model_path("bhand.sdf")))[0]
        self._plant.WeldFrames(self._plant.world_frame(), self._plant.GetFrameByName("wam_base", arm),
                               RigidTransform(self.X_WB))
        self._plant.WeldFrames(self._plant.GetFrameByName("wam_hand_mount", arm),
                               self._plant.GetFrameByName(barrett.HAND_PALM_BODY, hand))
        self._plant.Finalize()
        self._context = self._plant.CreateDefaultContext()
        self._palm = self._plant.GetFrameByName(barrett.HAND_PALM_BODY, hand)
        self._arm_q_start = min(self._plant.GetJointByName(n, arm).position_start() for n in barrett.WAM_JOINT_NAMES)
        self._nq = self._plant.num_positions()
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
        return self.X_WB @ barrett.wam_forward_kinematics(q)

    def _full(self, q_arm: np.ndarray) -> np.ndarray:
        q = np.zeros(self._nq)
        q[self._arm_q_start:self._arm_q_start + 7] = q_arm
        return q

    def solve(self, X_WH: np.ndarray, q_seed: np.ndarray) -> np.ndarray | None:
        """Joint angles putting H at ``X_WH``, near ``q_seed``; None when IK finds no solution."""
        ik = InverseKinematics(self._plant, self._context, with_joint_limits=True)
        target = RigidTransform(np.asarray(X_WH))
        p = target.translation()
        ik.AddPositionConstraint(self._palm, np.zeros(3), self._plant.world_frame(),
                                 p - POSITION_TOLERANCE_M, p + POSITION_TOLERANCE_M)
        ik.AddOrientationConstraint(self._palm, RotationMatrix(), self._plant.world_frame(), target.rotation(),
                                    ORIENTATION_TOLERANCE_RAD)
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
        return np.clip(q, self.q_lower, self.q_upper)

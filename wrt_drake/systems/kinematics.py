"""Arm kinematics for WRT execution: hand pose from arm joints, and joint paths for hand-pose waypoints.

Two robot variants share one interface (:class:`ArmKinematics`):

* :class:`GantryKinematics` - the floating hand's six gantry joints ``q = (x, y, z, yaw, pitch, roll)``
  with ``X_WE = T(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)`` for the gantry's end frame E and the hand welded at
  ``X_EH = Rz(-pi/2)``; closed form. The weld puts E's x axis along the hand's y axis (the axis the
  fingers close across), which stays horizontal for top-down, side and tilted grasps, so the gimbal
  singularity (E's x axis vertical) is never met by the grasps this package uses.
* :class:`WamKinematics` - the 7-DOF WAM; Drake's ``InverseKinematics`` on a kinematics-only plant,
  solved along a densely sampled Cartesian path, each solve seeded by the last.

``plan(X_WH_waypoints, q_from, scene=None)`` returns a dense joint path that moves the hand along straight
Cartesian segments through the waypoints (positions linear, orientations by slerp) or raises
:class:`Unreachable` naming the waypoint that cannot be reached. The transit to the first waypoint is a
straight joint line (:meth:`ArmKinematics.transit_path`); the WAM with a
:class:`~wrt_drake.systems.transit.TransitPlanner` keeps it clear of the ``scene`` instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake import poses
from wrt_drake.task.execution_machine import TransitScene
from wrt_drake.task.paths import densify_cartesian


class Unreachable(RuntimeError):
    """A WRT's hand pose cannot be reached by the arm (joint limits, workspace, or no IK solution)."""


@dataclass
class ArmKinematics:
    """Common interface: joint limits, velocity limits, the start configuration, FK and path planning."""

    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray
    q_start: np.ndarray

    @property
    def num_positions(self) -> int:
        return len(self.q_lower)

    def hand_pose(self, q: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def solve(self, X_WH: np.ndarray, q_seed: np.ndarray) -> np.ndarray | None:  # pragma: no cover
        raise NotImplementedError

    def solve_anywhere(self, X_WH: np.ndarray, q_near: np.ndarray, attempts: int = 12) -> np.ndarray | None:
        """IK from several seeds (``q_near`` first, then seeded-random ones); the solution nearest ``q_near``.

        Used where the arm may move freely in joint space (the transit to a WRT's first waypoint), so the
        local solver's basin of attraction does not decide reachability.
        """
        rng = np.random.default_rng(0)
        finite_lower = np.maximum(self.q_lower, -np.pi)
        finite_upper = np.minimum(self.q_upper, np.pi)
        seeds = [np.asarray(q_near, dtype=float), self.q_start]
        seeds += [rng.uniform(finite_lower, finite_upper) for _ in range(attempts)]
        best = None
        for seed in seeds:
            q = self.solve(X_WH, seed)
            if q is not None and self.within_limits(q):
                if best is None or np.linalg.norm(q - q_near) < np.linalg.norm(best - q_near):
                    best = q
                if seed is seeds[0] or seed is seeds[1]:
                    break
        return best

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-6) -> bool:
        return bool(np.all(q >= self.q_lower - tolerance) and np.all(q <= self.q_upper + tolerance))

    def transit_path(self, q_from: np.ndarray, q_first: np.ndarray, scene: TransitScene | None) -> np.ndarray:
        """The transit from ``q_from`` to the first waypoint's joints ``q_first``: the straight joint line
        ``q_from + (q_first - q_from) k / n``, ``n = max(1, ceil(max_j |q_first_j - q_from_j| / 0.05))``.
        ``scene`` is ignored here; a variant that checks collisions (the WAM with a
        :class:`~wrt_drake.systems.transit.TransitPlanner`) overrides this and may end at another joint
        solution for the same hand pose. Raises :class:`Unreachable`."""
        steps = max(1, int(np.ceil(np.max(np.abs(q_first - q_from)) / 0.05)))
        return np.stack([q_from + (q_first - q_from) * k / steps for k in range(steps + 1)])

    def plan(self, X_WH_waypoints: np.ndarray, q_from: np.ndarray, max_joint_jump: float = 0.35,
             names: list[str] | None = None, scene: TransitScene | None = None) -> np.ndarray:
        """Dense joint path from ``q_from`` through the hand waypoints.

        The waypoint-to-waypoint segments are straight Cartesian lines (the WRT's guarded approach must
        sweep exactly the space the estimator assumes). The transit from ``q_from`` to the first waypoint is
        :meth:`transit_path` (a straight line in joint space, unless a variant keeps it clear of ``scene``).
        Raises :class:`Unreachable` if a sample has no IK solution within joint limits, if consecutive
        samples jump by more than ``max_joint_jump`` rad (an IK branch switch the real arm could not
        follow), or if the transit finds no way.
        """
        X_WH_waypoints = np.asarray(X_WH_waypoints)
        label = (lambda k: names[k]) if names else (lambda k: f"waypoint {k}")
        q_from = np.asarray(q_from, dtype=float)
        q_first = self.solve_anywhere(X_WH_waypoints[0], q_from)
        if q_first is None or not self.within_limits(q_first):
            raise Unreachable(f"{label(0)} is out of reach: no joint solution for hand position "
                              f"{np.round(X_WH_waypoints[0][:3, 3], 3).tolist()} within the joint limits")
        try:
            path = list(self.transit_path(q_from, q_first, scene))
        except Unreachable as error:
            raise Unreachable(f"{label(0)}: {error}") from error
        if len(X_WH_waypoints) > 1:
            samples, towards = densify_cartesian(X_WH_waypoints)
            for X_WH, k in zip(samples[1:], towards[1:]):
                q = self.solve(X_WH, path[-1])
                if q is None or not self.within_limits(q):
                    raise Unreachable(f"{label(k)} is out of reach: no joint solution for hand position "
                                      f"{np.round(X_WH[:3, 3], 3).tolist()} within the joint limits")
                if np.max(np.abs(q - path[-1])) > max_joint_jump:
                    raise Unreachable(f"{label(k)}: the arm would have to jump between IK branches "
                                      f"({np.max(np.abs(q - path[-1])):.2f} rad in one step)")
                path.append(q)
        return np.stack(path)


X_EH_GANTRY = poses.transform(poses.rotation_z(-np.pi / 2))


class GantryKinematics(ArmKinematics):
    """The floating hand: ``q = (x, y, z, yaw, pitch, roll)``, ``X_WH = T(x,y,z) Rz(yaw) Ry(pitch) Rx(roll) X_EH``."""

    def __init__(self, q_start: np.ndarray, position_limit: float = 2.0, angle_limit: float = 4 * np.pi,
                 v_max_linear: float = 1.0, v_max_angular: float = 3.0, v_free_linear: float = 2.0,
                 v_free_angular: float = 6.0):
        lower = np.array([-position_limit] * 3 + [-angle_limit] * 3)
        super().__init__(q_lower=lower, q_upper=-lower,
                         v_max=np.array([v_max_linear] * 3 + [v_max_angular] * 3),
                         q_start=np.asarray(q_start, dtype=float))
        #: The joint speeds of motions clear of everything (the fast motion profile): the gantry model's limits
        #: (:data:`wrt_drake.robot.barrett.GANTRY_VELOCITY`), twice ``v_max``.
        self.v_free = np.array([v_free_linear] * 3 + [v_free_angular] * 3)

    def hand_pose(self, q: np.ndarray) -> np.ndarray:
        x, y, z, yaw, pitch, roll = q
        return poses.transform(poses.rotation_rpy(roll, pitch, yaw), np.array([x, y, z])) @ X_EH_GANTRY

    def solve(self, X_WH: np.ndarray, q_seed: np.ndarray) -> np.ndarray | None:
        X_WE = X_WH @ poses.invert(X_EH_GANTRY)
        roll, pitch, yaw = poses.rpy_from_rotation(X_WE[:3, :3])
        if abs(abs(pitch) - np.pi / 2) < 1e-3:
            return None  # gimbal singularity of the gantry's wrist
        angles = np.array([yaw, pitch, roll])
        seed = np.asarray(q_seed[3:6])
        # Unwrap each angle to the copy nearest the seed so the path is continuous.
        angles = seed + poses.wrap_angle(angles - seed)
        return np.concatenate([X_WE[:3, 3], angles])

    def plan(self, X_WH_waypoints: np.ndarray, q_from: np.ndarray, max_joint_jump: float = 0.35,
             names: list[str] | None = None, scene: TransitScene | None = None) -> np.ndarray:
        """As :meth:`ArmKinematics.plan` (``scene`` is ignored: the gantry's transit is fixed), but the hand
        turns at a clearance height ``z_c``, the higher of the hand's height at ``q_from`` and the first
        waypoint's: the transit rises straight up to ``z_c`` (if the
        first waypoint is higher), moves in joint space to the first waypoint raised to ``z_c``, and goes
        straight down to it (if it is lower). A straight line in the wrist's angles can swing the open fingers
        through the space beside the object (it did for the drill turned by 40 deg or more, and the cooler
        by -40 deg); above the object and the first waypoint it swings through free space.
        """
        X_WH_waypoints = np.asarray(X_WH_waypoints)
        q_from = np.asarray(q_from, dtype=float)
        z_from, z_first = float(self.hand_pose(q_from)[2, 3]), float(X_WH_waypoints[0][2, 3])
        z_clear = max(z_from, z_first)
        rise = [q_from]
        if z_clear > z_from + 1e-6:      # the gantry's z joint is the hand's height
            q_up = q_from.copy()
            q_up[2] += z_clear - z_from
            steps = max(1, int(np.ceil((z_clear - z_from) / 0.05)))
            rise = [q_from + (q_up - q_from) * k / steps for k in range(steps + 1)]
        if z_first < z_clear - 1e-6:
            above = X_WH_waypoints[0].copy()
            above[2, 3] = z_clear
            X_WH_waypoints = np.concatenate([above[None], X_WH_waypoints])
            names = None if names is None else ["clearance above " + names[0], *names]
        rest = super().plan(X_WH_waypoints, rise[-1], max_joint_jump, names)
        return np.concatenate([np.stack(rise), rest[1:]])

    @staticmethod
    def from_hand_pose(X_WH: np.ndarray) -> np.ndarray:
        """Gantry coordinates of a hand pose (angles in their principal range)."""
        X_WE = X_WH @ poses.invert(X_EH_GANTRY)
        roll, pitch, yaw = poses.rpy_from_rotation(X_WE[:3, :3])
        return np.concatenate([X_WE[:3, 3], [yaw, pitch, roll]])

"""World relative trajectories (WRTs): hand trajectories expressed in the object's frame.

A WRT ``tau`` and an object pose ``w`` determine a robot trajectory ``tau(w)``: the hand poses
``X_WH_k = X_WO(w) @ X_OH_k``. Executing it means: move to the common start configuration, follow the
waypoints with a guarded move (stop at the first sensed contact), then close each finger until it feels a
contact or is fully closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake import poses

GOAL, INFO, REORIENT = "goal", "info", "reorient"


@dataclass(frozen=True)
class WorldRelativeTrajectory:
    """A named hand trajectory in the object frame O.

    ``X_OH`` (K, 4, 4): hand waypoints; the hand moves through them in straight Cartesian segments.
    ``spread``: the finger spread (rad) held during the motion; ``preshape_inner``: the inner-joint angle
    (rad) of every finger during the motion (0 = straight out, fully open).
    ``kind``: ``"goal"``, ``"info"`` or ``"reorient"``; ``reorientation_angle`` (rad): how far a re-orientation
    WRT means to turn the object about its centre of mass.
    ``finger_speed_rad_s``: how fast the fingers close after the guarded move, and open again when the hand lets
    go (rad/s of every inner joint); None: the execution's ``finger_speed_rad_s``. A closing finger that meets
    the object stops on it, but only after an impact whose impulse grows with this speed: a light, tall object
    (the toblerone on the WAM, see ``wam_finger_speed_rad_s`` in its object file) is pushed over by it.
    """

    name: str
    kind: str
    X_OH: np.ndarray
    spread: float = 0.0
    preshape_inner: float = 0.0
    description: str = ""
    reorientation_angle: float = 0.0
    finger_speed_rad_s: float | None = None

    def __post_init__(self):
        X_OH = np.asarray(self.X_OH, dtype=float)
        if X_OH.ndim != 3 or X_OH.shape[1:] != (4, 4) or len(X_OH) < 1:
            raise ValueError(f"WRT {self.name!r}: X_OH must have shape (K, 4, 4), got {X_OH.shape}")
        if self.kind not in (GOAL, INFO, REORIENT):
            raise ValueError(f"WRT {self.name!r}: unknown kind {self.kind!r}")
        if self.finger_speed_rad_s is not None and not (np.isfinite(self.finger_speed_rad_s)
                                                       and self.finger_speed_rad_s > 0.0):
            raise ValueError(f"WRT {self.name!r}: finger_speed_rad_s must be a finite number > 0, "
                             f"got {self.finger_speed_rad_s!r}")
        object.__setattr__(self, "X_OH", X_OH)

    def instantiate(self, X_WO: np.ndarray) -> np.ndarray:
        """``tau(w)``: the hand waypoints in world, ``X_WH_k = X_WO @ X_OH_k`` (K, 4, 4)."""
        return np.einsum("ij,kjl->kil", np.asarray(X_WO, dtype=float), self.X_OH)

    def preshape_command(self) -> np.ndarray:
        """The hand command held during the motion, ``[spread, f1, f2, f3]`` (rad): the finger spread and every
        inner joint at ``preshape_inner``."""
        return np.array([self.spread, self.preshape_inner, self.preshape_inner, self.preshape_inner])

    @property
    def X_OH_final(self) -> np.ndarray:
        return self.X_OH[-1]


def approach_wrt(name: str, kind: str, X_OH_final: np.ndarray, approach_H: np.ndarray,
                 distance: float, spread: float = 0.0, preshape_inner: float = 0.0,
                 description: str = "") -> WorldRelativeTrajectory:
    """A two-waypoint WRT: a stand-off ``distance`` back along ``-approach_H`` (in the hand frame), then a
    straight move to ``X_OH_final``."""
    approach_H = np.asarray(approach_H, dtype=float)
    approach_H = approach_H / np.linalg.norm(approach_H)
    X_HS = poses.transform(p=-distance * approach_H)
    waypoints = np.stack([X_OH_final @ X_HS, X_OH_final])
    return WorldRelativeTrajectory(name=name, kind=kind, X_OH=waypoints, spread=spread,
                                   preshape_inner=preshape_inner, description=description)

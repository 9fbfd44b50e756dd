"""Executing a WRT against the estimator's geometry: the noise-free observation the models predict.

No physics: the object stays where it is and the hand moves kinematically. The hand's surface samples
are swept along the WRT (straight Cartesian segments, ``step`` apart) from the common start pose; the arm
motion stops at the first sample where a *sensed* hand surface is inside the object (unsensed surfaces
pass through: the model assumes no unsensed contacts); then each finger not yet touching closes in
``finger_step`` increments (fingertip coupled ``tip = inner / 3``) until one of its sensed surfaces touches or
it is fully closed. Readings follow the sensor model: a fingertip reports the mean of its touching samples
and the object's outward normal there; a pad reports its centre and its inward normal.

This is the paper's *nominal observation* (section IV-A.2) for a true pose, and the synthetic observation
the tests feed the estimator.
"""

from __future__ import annotations

import functools

import numpy as np

from wrt_drake import poses
from wrt_drake.geometry.hand_points import HAND_REACH_M, hand_link_poses, primitive_surface_points
from wrt_drake.geometry.sdf import SignedDistanceGrid
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS, Aspect, Contact, Observation
from wrt_drake.task.paths import densify_cartesian
from wrt_drake.task.wrt import WorldRelativeTrajectory

SAMPLE_SPACING_M = 0.004


@functools.lru_cache(maxsize=4)
def _sensor_samples(spacing: float):
    """Per link: surface samples in the link frame and the sensor index of each (-1: unsensed)."""
    sensor_index = {(s.body, g): k for k, s in enumerate(barrett.SENSORS) for g in s.geometry}
    per_link: dict[str, tuple[list, list]] = {}
    for prim in barrett.HAND_PRIMITIVES:
        points = primitive_surface_points(prim, spacing)
        label = sensor_index.get((prim.body, prim.name), -1)
        chunks = per_link.setdefault(prim.body, ([], []))
        chunks[0].append(points)
        chunks[1].append(np.full(len(points), label))
    return {link: (np.vstack(p), np.concatenate(l)) for link, (p, l) in per_link.items()}


def _finger_of(link: str) -> str | None:
    for i in barrett.FINGERS:
        if link in (barrett.inner_body(i), barrett.tip_body(i)) or (i in (1, 2) and link == barrett.knuckle_body(i)):
            return f"f{i}"
    return None


class GeometricExecutor:
    """Noise-free WRT execution against one object's signed-distance grid (see the module docstring)."""

    def __init__(self, sdf: SignedDistanceGrid, X_WH_start: np.ndarray, step: float = 0.002,
                 finger_step: float = 0.02, spacing: float = SAMPLE_SPACING_M):
        self.sdf = sdf
        self.X_WH_start = np.asarray(X_WH_start, dtype=float)
        self.step = step
        self.finger_step = finger_step
        self._samples = _sensor_samples(float(spacing))
        inside = sdf.values < 0
        nodes = np.argwhere(inside) * sdf.spacing + sdf.origin
        self._object_radius = float(np.hypot(nodes[:, 0], nodes[:, 1]).max()) + sdf.spacing
        self._object_top = float(nodes[:, 2].max()) + sdf.spacing

    def _touching(self, X_WH: np.ndarray, hand_q: np.ndarray, X_OW: np.ndarray, links) -> dict[int, list]:
        """{sensor index: [(p_W, n_W), ...]} of the sensed samples inside the object."""
        X_HB = hand_link_poses(hand_q)
        touched: dict[int, list] = {}
        for link in links:
            points_B, labels = self._samples[link]
            sensed = labels >= 0
            if not sensed.any():
                continue
            X_WB = X_WH @ X_HB[link][0]
            p_W = points_B[sensed] @ X_WB[:3, :3].T + X_WB[:3, 3]
            p_O = p_W @ X_OW[:3, :3].T + X_OW[:3, 3]
            d, n_O = self.sdf.distance_and_normal(p_O)
            inside = d < 0.0
            for k in np.nonzero(inside)[0]:
                n_W = X_OW[:3, :3].T @ n_O[k]
                touched.setdefault(int(labels[sensed][k]), []).append((p_W[k], n_W, X_WB))
        return touched

    @staticmethod
    def _readings(touched: dict[int, list]) -> tuple[Contact, ...]:
        contacts = []
        for index in sorted(touched):
            sensor = barrett.SENSORS[index]
            points = np.stack([p for p, _, _ in touched[index]])
            normals = np.stack([n for _, n, _ in touched[index]])
            if sensor.kind == "fingertip_ft":
                n = normals.mean(axis=0)
                contacts.append(Contact(sensor=sensor.name, kind=sensor.kind, p_W=points.mean(axis=0),
                                        n_W=n / np.linalg.norm(n)))
            else:
                X_WB = touched[index][0][2]
                contacts.append(Contact(sensor=sensor.name, kind=sensor.kind,
                                        p_W=X_WB[:3, :3] @ sensor.p_BC + X_WB[:3, 3],
                                        n_W=-(X_WB[:3, :3] @ sensor.n_B)))
        return tuple(contacts)

    def execute(self, wrt: WorldRelativeTrajectory, X_WO_assumed: np.ndarray, w_true) -> Observation:
        """The observation of ``wrt`` instantiated at ``X_WO_assumed`` when the object is at ``w_true``."""
        X_OW = poses.invert(poses.planar_pose_matrix(*w_true))
        preshape = np.array(hand_layout.expand_command(wrt.preshape_command()))
        waypoints = np.concatenate([self.X_WH_start[None], wrt.instantiate(X_WO_assumed)])
        samples, _ = densify_cartesian(waypoints, max_step=self.step, max_angle_step=0.02)
        all_links = list(self._samples)
        arm_contacts: tuple[Contact, ...] = ()
        end = len(samples) - 1
        X_WO = poses.invert(X_OW)
        reach = self._object_radius + HAND_REACH_M
        for k, X_WH in enumerate(samples):
            if np.linalg.norm(X_WH[:2, 3] - X_WO[:2, 3]) > reach or X_WH[2, 3] > self._object_top + HAND_REACH_M:
                continue  # too far for any hand point to touch the object
            touched = self._touching(X_WH, preshape, X_OW, all_links)
            if touched:
                arm_contacts, end = self._readings(touched), k
                break
        X_final = samples[end]
        arm = Aspect(name=ARM_ASPECT, X_WH_path=samples[: end + 1],
                     hand_q_path=np.repeat(preshape[None], end + 1, axis=0),
                     contacts=arm_contacts, stopped_by_contact=bool(arm_contacts))
        aspects = [arm]
        felt_by_finger = {f: tuple(c for c in arm_contacts
                                   if barrett.sensor_by_name(c.sensor).finger == int(f[1])) for f in FINGER_ASPECTS}
        for finger in FINGER_ASPECTS:
            i = int(finger[1])
            links = [link for link in all_links if _finger_of(link) == finger]
            q = preshape.copy()
            path = [q.copy()]
            contacts = felt_by_finger[finger]
            inner = hand_layout.INNER_INDICES[i - 1]
            while not contacts and q[inner] < hand_layout.INNER_MAX:
                q[inner] = min(q[inner] + self.finger_step, hand_layout.INNER_MAX)
                q[inner + 1] = min(q[inner] * hand_layout.TIP_RATIO, hand_layout.TIP_MAX)
                path.append(q.copy())
                touched = self._touching(X_final, q, X_OW, links)
                contacts = self._readings(touched) if touched else ()
            aspects.append(Aspect(name=finger, X_WH_path=X_final[None], hand_q_path=np.stack(path),
                                  contacts=contacts, stopped_by_contact=bool(contacts)))
        return Observation(wrt_name=wrt.name, X_WO_assumed=np.asarray(X_WO_assumed), aspects=tuple(aspects),
                           arm_q_final=np.zeros(0))

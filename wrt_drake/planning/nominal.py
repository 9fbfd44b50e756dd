"""Nominal observations (section IV-A.2): the noise-free contacts of a WRT for every canonical offset.

A WRT instantiated at ``w_hat`` while the object is at ``w`` gives, by planar invariance, the same
observation in ``w_hat``'s frame as the WRT instantiated at the origin with the object at the offset
``delta = w_hat^-1 (+) w``. For every offset of an offset grid (default: the cell offsets of the belief grid,
about 24 000 as in the paper) the WRT is executed kinematically against the estimator's geometry: the hand
follows the waypoints until a sensed surface touches the object, then each finger closes until one of its
sensed surfaces touches. The result records, per offset, the sensors in contact and, for each fingertip
sensor, the contact location and normal (mean of its touching samples) in the instantiation frame. The
transit from the start pose is not part of it (the start pose is far from the object).

One compiled pass over all offsets; the result is cached on disk keyed by the WRT, the geometry and the
offset grid.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numba as nb

import numpy as np

from wrt_drake.cache import atomic_write_bytes, cache_key, cache_path, computing
from wrt_drake.geometry.hand_points import hand_link_poses, primitive_surface_points
from wrt_drake.geometry.sdf import SignedDistanceGrid, sample_distance, sample_distance_normal
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.task.paths import densify_cartesian
from wrt_drake.task.wrt import WorldRelativeTrajectory

NUM_SENSORS = len(barrett.SENSORS)
FINGERTIP_SENSORS = tuple(k for k, s in enumerate(barrett.SENSORS) if s.kind == "fingertip_ft")
SAMPLE_SPACING_M = 0.005
PATH_STEP_M = 0.003
FINGER_STEP_RAD = 0.06


@dataclass(frozen=True)
class NominalObservations:
    """Per offset (flattened offset grid): ``arm_stop`` (path sample index where the arm stopped, or the last),
    ``contact_mask`` (bit k set: sensor k of barrett.SENSORS touched, in any aspect), ``tip_location`` and
    ``tip_normal`` (n, 3 fingertips, 3) in the instantiation frame (NaN where that fingertip did not touch)."""

    offsets: np.ndarray          # (n, 3) offsets (x, y, theta)
    arm_stop: np.ndarray         # (n,)
    contact_mask: np.ndarray     # (n,) int64
    tip_location: np.ndarray     # (n, 3, 3)
    tip_normal: np.ndarray       # (n, 3, 3)

    @property
    def size(self) -> int:
        return len(self.offsets)


def _sensed_samples(spacing: float):
    """Sensed surface samples per link (points in the link frame, sensor index)."""
    index = {(s.body, g): k for k, s in enumerate(barrett.SENSORS) for g in s.geometry}
    per_link: dict[str, tuple[list, list]] = {}
    for prim in barrett.HAND_PRIMITIVES:
        k = index.get((prim.body, prim.name))
        if k is None:
            continue
        points = primitive_surface_points(prim, spacing)
        entry = per_link.setdefault(prim.body, ([], []))
        entry[0].append(points)
        entry[1].append(np.full(len(points), k, dtype=np.int64))
    return {link: (np.vstack(p), np.concatenate(l)) for link, (p, l) in per_link.items()}


def _points_in_hand(samples, links, hand_q: np.ndarray):
    """Sensed points of ``links`` in the hand frame at joint angles ``hand_q``, and their sensor indices."""
    X_HB = hand_link_poses(hand_q)
    points, labels = [], []
    for link in links:
        if link not in samples:
            continue
        p_B, lab = samples[link]
        X = X_HB[link][0]
        points.append(p_B @ X[:3, :3].T + X[:3, 3])
        labels.append(lab)
    return np.vstack(points), np.concatenate(labels)


def _groups(points: np.ndarray, labels: np.ndarray):
    """Sort points by sensor and give each sensor's range, bounding-sphere centre and radius."""
    order = np.argsort(labels, kind="stable")
    points, labels = points[order], labels[order]
    keys, starts = np.unique(labels, return_index=True)
    ends = np.append(starts[1:], len(labels))
    centres = np.stack([points[a:b].mean(axis=0) for a, b in zip(starts, ends)])
    radii = np.array([np.linalg.norm(points[a:b] - c, axis=1).max() for a, b, c in zip(starts, ends, centres)])
    return points, labels, np.stack([starts, ends], axis=1).astype(np.int64), centres, radii


def _finger_links(i: int) -> tuple[str, ...]:
    return ((barrett.knuckle_body(i),) if i in (1, 2) else ()) + (barrett.inner_body(i), barrett.tip_body(i))


@nb.njit(cache=True, inline="always")
def _sphere_may_touch(X, cx, cy, cz, r, c, s, tx, ty, lo, hi):
    """Whether a sphere (centre (cx, cy, cz) in the hand frame, radius r) at hand pose X can reach the
    object's negative-region box at pose (tx, ty, theta)."""
    px = X[0, 0] * cx + X[0, 1] * cy + X[0, 2] * cz + X[0, 3] - tx
    py = X[1, 0] * cx + X[1, 1] * cy + X[1, 2] * cz + X[1, 3] - ty
    pz = X[2, 0] * cx + X[2, 1] * cy + X[2, 2] * cz + X[2, 3]
    qx, qy = c * px + s * py, -s * px + c * py
    dx = max(lo[0] - qx, 0.0, qx - hi[0])
    dy = max(lo[1] - qy, 0.0, qy - hi[1])
    dz = max(lo[2] - pz, 0.0, pz - hi[2])
    return dx * dx + dy * dy + dz * dz <= r * r


@nb.njit(cache=True, inline="always")
def _inside(values, ox, oy, oz, h, lo, hi, c, s, tx, ty, px, py, pz):
    """phi_O of world point p for the object at (tx, ty, theta) with (c, s) = (cos, sin) theta; 1.0 if
    outside the negative region's box (cannot be inside)."""
    dx, dy = px - tx, py - ty
    qx, qy = c * dx + s * dy, -s * dx + c * dy
    if qx < lo[0] or qx > hi[0] or qy < lo[1] or qy > hi[1] or pz < lo[2] or pz > hi[2]:
        return 1.0
    return sample_distance(values, ox, oy, oz, h, qx, qy, pz)


@nb.njit(cache=True, inline="always")
def _record_tip(slot, d, px, py, pz, values, ox, oy, oz, h, c, s, tx, ty, tip_loc, tip_n, tip_count):
    """Add a touching sample of fingertip ``slot`` (if the sensor is a fingertip) to offset d's sums of
    locations and outward normals (normals rotated from O back to the instantiation frame)."""
    if slot < 0:
        return
    dx, dy = px - tx, py - ty
    _, gx, gy, gz = sample_distance_normal(values, ox, oy, oz, h, c * dx + s * dy, -s * dx + c * dy, pz)
    tip_loc[d, slot, 0] += px
    tip_loc[d, slot, 1] += py
    tip_loc[d, slot, 2] += pz
    tip_n[d, slot, 0] += c * gx - s * gy
    tip_n[d, slot, 1] += s * gx + c * gy
    tip_n[d, slot, 2] += gz
    tip_count[d, slot] += 1


@nb.njit(cache=True, parallel=True)
def _nominal_kernel(offsets, path, arm_points, arm_labels, arm_groups, arm_centres, arm_radii, finger_points,
                    finger_labels, finger_count, finger_centres, finger_radius,
                    values, ox, oy, oz, h, lo, hi, reach, tip_slot, arm_stop, mask, tip_loc, tip_n, tip_count):
    n = offsets.shape[0]
    S = path.shape[0]
    cx_obj = 0.5 * (lo[0] + hi[0])
    cy_obj = 0.5 * (lo[1] + hi[1])
    for d in nb.prange(n):
        tx, ty, th = offsets[d, 0], offsets[d, 1], offsets[d, 2]
        c, s = math.cos(th), math.sin(th)
        # The object's box centre in world (the instantiation frame), for skipping far hand samples.
        wx = tx + c * cx_obj - s * cy_obj
        wy = ty + s * cx_obj + c * cy_obj
        stop = S - 1
        bits = 0
        for k in range(S):
            X = path[k]
            if (X[0, 3] - wx) ** 2 + (X[1, 3] - wy) ** 2 > reach * reach:
                continue
            touched = 0
            for g in range(arm_groups.shape[0]):
              if not _sphere_may_touch(X, arm_centres[g, 0], arm_centres[g, 1], arm_centres[g, 2], arm_radii[g],
                                       c, s, tx, ty, lo, hi):
                continue
              for m in range(arm_groups[g, 0], arm_groups[g, 1]):
                px = X[0, 0] * arm_points[m, 0] + X[0, 1] * arm_points[m, 1] + X[0, 2] * arm_points[m, 2] + X[0, 3]
                py = X[1, 0] * arm_points[m, 0] + X[1, 1] * arm_points[m, 1] + X[1, 2] * arm_points[m, 2] + X[1, 3]
                pz = X[2, 0] * arm_points[m, 0] + X[2, 1] * arm_points[m, 1] + X[2, 2] * arm_points[m, 2] + X[2, 3]
                if _inside(values, ox, oy, oz, h, lo, hi, c, s, tx, ty, px, py, pz) < 0.0:
                    touched += 1
                    bits |= 1 << arm_labels[m]
                    _record_tip(tip_slot[arm_labels[m]], d, px, py, pz, values, ox, oy, oz, h, c, s, tx, ty,
                                tip_loc, tip_n, tip_count)
            if touched > 0:
                stop = k
                break
        arm_stop[d] = stop
        X = path[stop]
        # Each finger not already touching closes until one of its sensed surfaces touches.
        for f in range(finger_points.shape[0]):
            if (bits & finger_count[f, 1]) != 0:
                continue  # this finger's sensors already felt the object when the arm stopped
            for a in range(finger_points.shape[1]):
                touched = 0
                if not _sphere_may_touch(X, finger_centres[f, a, 0], finger_centres[f, a, 1],
                                         finger_centres[f, a, 2], finger_radius[f], c, s, tx, ty, lo, hi):
                    continue
                for m in range(finger_count[f, 0]):
                    p0, p1, p2 = finger_points[f, a, m, 0], finger_points[f, a, m, 1], finger_points[f, a, m, 2]
                    px = X[0, 0] * p0 + X[0, 1] * p1 + X[0, 2] * p2 + X[0, 3]
                    py = X[1, 0] * p0 + X[1, 1] * p1 + X[1, 2] * p2 + X[1, 3]
                    pz = X[2, 0] * p0 + X[2, 1] * p1 + X[2, 2] * p2 + X[2, 3]
                    if _inside(values, ox, oy, oz, h, lo, hi, c, s, tx, ty, px, py, pz) < 0.0:
                        touched += 1
                        bits |= 1 << finger_labels[f, m]
                        _record_tip(tip_slot[finger_labels[f, m]], d, px, py, pz, values, ox, oy, oz, h, c, s,
                                    tx, ty, tip_loc, tip_n, tip_count)
                if touched > 0:
                    break
        mask[d] = bits


def nominal_observations(wrt: WorldRelativeTrajectory, sdf: SignedDistanceGrid, offsets: np.ndarray,
                         use_cache: bool = True) -> NominalObservations:
    """The nominal observation of ``wrt`` for every offset (see the module docstring)."""
    offsets = np.ascontiguousarray(offsets, dtype=float).reshape(-1, 3)
    key = cache_key("nominal-v1", wrt.name, wrt.kind, wrt.X_OH.tobytes(), wrt.spread, wrt.preshape_inner,
                    sdf.values.tobytes()[:1 << 20], sdf.values.shape, sdf.origin.tolist(), sdf.spacing,
                    offsets.tobytes(), SAMPLE_SPACING_M, PATH_STEP_M, FINGER_STEP_RAD)
    path_file = cache_path("nominal", key, ".npz")
    if not use_cache:
        return _compute_nominal(wrt, sdf, offsets)
    cached = _read_nominal(path_file, offsets)
    if cached is not None:
        return cached
    with computing(path_file):          # another process may be computing this entry: wait, then read it
        cached = _read_nominal(path_file, offsets)
        if cached is not None:
            return cached
        result = _compute_nominal(wrt, sdf, offsets)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, arm_stop=result.arm_stop, mask=result.contact_mask, tip_location=result.tip_location,
                            tip_normal=result.tip_normal)
        atomic_write_bytes(path_file, buffer.getvalue())
    return result


def _read_nominal(path_file, offsets) -> NominalObservations | None:
    """The cached nominal observations at ``path_file``, or None when the entry does not exist yet."""
    if not path_file.exists():
        return None
    data = np.load(path_file)
    return NominalObservations(offsets, data["arm_stop"], data["mask"], data["tip_location"], data["tip_normal"])


def _compute_nominal(wrt, sdf, offsets) -> NominalObservations:
    """The nominal observations of ``wrt`` at ``offsets`` (no cache): the kernel run over every offset."""
    samples = _sensed_samples(SAMPLE_SPACING_M)
    preshape = np.array(hand_layout.expand_command(wrt.preshape_command()))
    path, _ = densify_cartesian(wrt.X_OH, max_step=PATH_STEP_M, max_angle_step=0.02)
    arm_points, arm_labels, arm_groups, arm_centres, arm_radii = _groups(
        *_points_in_hand(samples, list(samples), preshape[None]))
    # Finger sweeps: finger f's sensed points in H at each closing angle (padded to a common size).
    angles = np.arange(wrt.preshape_inner + FINGER_STEP_RAD, hand_layout.INNER_MAX + 1e-9, FINGER_STEP_RAD)
    per_finger = []
    for i in barrett.FINGERS:
        inner = hand_layout.INNER_INDICES[i - 1]
        sweep = []
        for a in angles:
            q = preshape.copy()
            q[inner] = a
            q[inner + 1] = min(a * hand_layout.TIP_RATIO, hand_layout.TIP_MAX)
            sweep.append(_points_in_hand(samples, _finger_links(i), q[None]))
        per_finger.append(sweep)
    M = max(len(p) for sweep in per_finger for p, _ in sweep)
    finger_points = np.zeros((3, len(angles), M, 3))
    finger_labels = np.zeros((3, M), dtype=np.int64)
    finger_count = np.zeros((3, 2), dtype=np.int64)
    finger_centres = np.zeros((3, len(angles), 3))
    finger_radius = np.zeros(3)
    for f, sweep in enumerate(per_finger):
        for a, (p, lab) in enumerate(sweep):
            finger_points[f, a, :len(p)] = p
            finger_centres[f, a] = p.mean(axis=0)
            finger_radius[f] = max(finger_radius[f], float(np.linalg.norm(p - p.mean(axis=0), axis=1).max()))
        finger_labels[f, :len(sweep[0][1])] = sweep[0][1]
        finger_count[f, 0] = len(sweep[0][1])
        finger_count[f, 1] = int(sum(1 << int(k) for k in set(sweep[0][1].tolist())))
    tip_slot = np.full(NUM_SENSORS, -1, dtype=np.int64)
    for slot, k in enumerate(FINGERTIP_SENSORS):
        tip_slot[k] = slot
    lo, hi, _ = sdf.negative_region
    extent = float(np.linalg.norm(hi[:2] - lo[:2]) / 2)
    n = len(offsets)
    arm_stop = np.zeros(n, dtype=np.int64)
    mask = np.zeros(n, dtype=np.int64)
    tip_loc = np.zeros((n, 3, 3))
    tip_n = np.zeros((n, 3, 3))
    tip_count = np.zeros((n, 3))
    _nominal_kernel(offsets, np.ascontiguousarray(path), arm_points, arm_labels, arm_groups, arm_centres,
                    arm_radii, finger_points, finger_labels, finger_count, finger_centres, finger_radius, sdf.values, float(sdf.origin[0]), float(sdf.origin[1]), float(sdf.origin[2]),
                    float(sdf.spacing), lo, hi, extent + 0.25, tip_slot, arm_stop, mask, tip_loc, tip_n, tip_count)
    with np.errstate(invalid="ignore", divide="ignore"):
        tip_loc = tip_loc / tip_count[..., None]
        norms = np.linalg.norm(tip_n, axis=-1, keepdims=True)
        tip_n = tip_n / norms
    tip_loc[tip_count == 0] = np.nan
    tip_n[tip_count == 0] = np.nan
    return NominalObservations(offsets, arm_stop, mask, tip_loc, tip_n)

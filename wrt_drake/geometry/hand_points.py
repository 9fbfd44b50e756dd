"""Surface samples of the BarrettHand's collision primitives, their forward kinematics and swept paths.

:func:`hand_surface_points` samples the surface of every primitive of
:data:`wrt_drake.robot.barrett.HAND_PRIMITIVES` (boxes, cylinders, capsules) on a near-regular pattern of
about ``spacing`` (default 4.5 mm), groups the samples by link and expresses them in each link's body
frame B (points_B). Samples strictly inside another primitive of the same link are dropped (they are
inside the hand and cannot be its deepest point of contact).

Kinematics (as in ``models/bhand.sdf`` and :func:`wrt_drake.robot.barrett.hand_finger_poses`), with the
hand joints q in :data:`wrt_drake.robot.hand_layout.JOINT_NAMES` order:

* X_HN_i(q) = X_HN[i] Rz(sign_i q_spread_i) for the knuckle of finger i = 1, 2;
* X_HI_i(q) = X_HN_i(q) X_NI Rz(q_inner_i) (finger 3: X_HI3 Rz(q_inner_3));
* X_HT_i(q) = X_HI_i(q) X_IT Rz(q_tip_i).

A hand point p_B of link B is at p_W = X_WH X_HB(q) p_B in the world.

:func:`swept_points` samples the volume swept by the points along a path of hand poses: it inserts
intermediate configurations (positions and joint angles interpolated linearly, hand orientations by
slerp) until no point moves more than ``max_step`` between consecutive samples, then keeps one point per
cubic voxel of side ``max_step``. Every point of the swept set is then within sqrt(3) max_step of a
returned point.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.spatial.transform import Rotation

from wrt_drake.robot import barrett as B
from wrt_drake.robot.hand_layout import JOINT_NAMES

DEFAULT_SPACING_M = 0.0045
DEFAULT_MAX_STEP_M = 0.003

PALM_LINKS = (B.HAND_PALM_BODY,)
#: No point of the hand is farther than this from the hand frame's origin (open fingers reach ~0.17 m).
HAND_REACH_M = 0.22


def finger_links(i: int) -> tuple[str, ...]:
    """Body names of finger i's moving links: (knuckle,) inner, tip; F3 has no moving knuckle."""
    return ((B.knuckle_body(i),) if i in (1, 2) else ()) + (B.inner_body(i), B.tip_body(i))


HAND_LINKS: tuple[str, ...] = PALM_LINKS + finger_links(1) + finger_links(2) + finger_links(3)
_Q = {name: k for k, name in enumerate(JOINT_NAMES)}


# ----------------------------------------------------------------------------------------------
# Sampling primitive surfaces (in the primitive frame G).


def _count(length: float, spacing: float) -> int:
    return max(2, int(math.ceil(length / spacing - 1e-9)) + 1)


def _box_surface(size, spacing: float) -> np.ndarray:
    half = np.asarray(size, dtype=float) / 2
    out = []
    for a in range(3):
        b, c = [x for x in range(3) if x != a]
        u = np.linspace(-half[b], half[b], _count(2 * half[b], spacing))
        v = np.linspace(-half[c], half[c], _count(2 * half[c], spacing))
        U, V = np.meshgrid(u, v, indexing="ij")
        for sign in (-1.0, 1.0):
            face = np.zeros((U.size, 3))
            face[:, a] = sign * half[a]
            face[:, b] = U.ravel()
            face[:, c] = V.ravel()
            out.append(face)
    return np.vstack(out)


def _ring(radius: float, z: float, spacing: float) -> np.ndarray:
    n = max(8, int(math.ceil(2 * math.pi * radius / spacing)))
    phi = np.arange(n) * 2 * math.pi / n
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.full(n, z)])


def _disc(radius: float, z: float, spacing: float) -> np.ndarray:
    m = max(1, int(math.ceil(radius / spacing)))
    rings = [np.array([[0.0, 0.0, z]])]
    rings += [_ring(radius * k / m, z, spacing) for k in range(1, m + 1)]
    return np.vstack(rings)


def _cylinder_side(radius: float, length: float, spacing: float) -> np.ndarray:
    zs = np.linspace(-length / 2, length / 2, _count(length, spacing))
    return np.vstack([_ring(radius, z, spacing) for z in zs])


def _hemisphere(radius: float, z0: float, sign: float, spacing: float) -> np.ndarray:
    m = max(1, int(math.ceil(0.5 * math.pi * radius / spacing)))
    out = [np.array([[0.0, 0.0, z0 + sign * radius]])]
    for k in range(1, m + 1):  # polar angle from the pole down to the equator
        a = 0.5 * math.pi * k / m
        out.append(_ring(radius * math.sin(a), z0 + sign * radius * math.cos(a), spacing))
    return np.vstack(out)


def primitive_surface_points(prim: B.Primitive, spacing: float = DEFAULT_SPACING_M) -> np.ndarray:
    """Points on the surface of ``prim`` (about ``spacing`` apart) in its body frame B: points_B (n, 3)."""
    if prim.shape == "box":
        pts = _box_surface(prim.size, spacing)
    elif prim.shape == "cylinder":
        r, L = prim.size
        pts = np.vstack([_cylinder_side(r, L, spacing), _disc(r, -L / 2, spacing), _disc(r, L / 2, spacing)])
    elif prim.shape == "capsule":
        r, L = prim.size
        pts = np.vstack([_cylinder_side(r, L, spacing), _hemisphere(r, -L / 2, -1.0, spacing),
                         _hemisphere(r, L / 2, 1.0, spacing)])
    else:
        raise ValueError(f"{prim.name}: unknown primitive shape {prim.shape!r}")
    pts = np.unique(np.round(pts, 12), axis=0)  # shared box edges and corners
    return pts @ prim.X_BG[:3, :3].T + prim.X_BG[:3, 3]


def strictly_inside(prim: B.Primitive, points_B: np.ndarray, tol: float = 1e-7) -> np.ndarray:
    """(n,) bool: the points are inside ``prim`` by more than ``tol`` (m)."""
    p = (points_B - prim.X_BG[:3, 3]) @ prim.X_BG[:3, :3]  # in G
    if prim.shape == "box":
        return np.all(np.abs(p) < np.asarray(prim.size) / 2 - tol, axis=1)
    r, L = prim.size
    rho = np.hypot(p[:, 0], p[:, 1])
    if prim.shape == "cylinder":
        return (rho < r - tol) & (np.abs(p[:, 2]) < L / 2 - tol)
    zc = np.clip(p[:, 2], -L / 2, L / 2)
    return np.hypot(rho, p[:, 2] - zc) < r - tol


@lru_cache(maxsize=8)
def _surface_points(spacing: float) -> dict[str, np.ndarray]:
    by_body: dict[str, list[B.Primitive]] = {}
    for prim in B.HAND_PRIMITIVES:
        by_body.setdefault(prim.body, []).append(prim)
    out = {}
    for body in HAND_LINKS:
        prims = by_body[body]
        chunks = []
        for prim in prims:
            pts = primitive_surface_points(prim, spacing)
            for other in prims:
                if other is not prim:
                    pts = pts[~strictly_inside(other, pts)]
            chunks.append(pts)
        pts = np.unique(np.round(np.vstack(chunks), 12), axis=0)  # faces shared by touching primitives
        pts.setflags(write=False)
        out[body] = pts
    return out


def hand_surface_points(spacing: float = DEFAULT_SPACING_M) -> dict[str, np.ndarray]:
    """{link body name: points_B (n, 3)}: surface samples of the hand's collision primitives, per link,
    in the link's body frame (read-only arrays, memoised)."""
    return _surface_points(float(spacing))


# ----------------------------------------------------------------------------------------------
# Forward kinematics (vectorised over configurations).


def _rz(angles: np.ndarray) -> np.ndarray:
    """(K, 4, 4) rotations about z."""
    X = np.zeros((len(angles), 4, 4))
    c, s = np.cos(angles), np.sin(angles)
    X[:, 0, 0], X[:, 0, 1], X[:, 1, 0], X[:, 1, 1] = c, -s, s, c
    X[:, 2, 2] = X[:, 3, 3] = 1.0
    return X


def hand_link_poses(hand_q: np.ndarray) -> dict[str, np.ndarray]:
    """{link: X_HB (K, 4, 4)}: pose of every hand link in H for joint angles hand_q (K, 8) (or (8,),
    giving K = 1), in :data:`~wrt_drake.robot.hand_layout.JOINT_NAMES` order."""
    q = np.atleast_2d(np.asarray(hand_q, dtype=float))
    K = len(q)
    out = {B.HAND_PALM_BODY: np.broadcast_to(np.eye(4), (K, 4, 4))}
    for i in B.FINGERS:
        if i in (1, 2):
            X_HN = B.X_HN[i] @ _rz(B.SPREAD_SIGN[i] * q[:, _Q[B.spread_joint(i)]])
            out[B.knuckle_body(i)] = X_HN
            X_HI = X_HN @ B.X_NI @ _rz(q[:, _Q[B.inner_joint(i)]])
        else:
            X_HI = B.X_HI3 @ _rz(q[:, _Q[B.inner_joint(i)]])
        out[B.inner_body(i)] = X_HI
        out[B.tip_body(i)] = X_HI @ B.X_IT @ _rz(q[:, _Q[B.tip_joint(i)]])
    return out


def _links(links) -> tuple[str, ...]:
    if links is None:
        return HAND_LINKS
    links = (links,) if isinstance(links, str) else tuple(links)
    unknown = [name for name in links if name not in HAND_LINKS]
    if unknown:
        raise KeyError(f"not hand links: {unknown}; choose from {HAND_LINKS}")
    return links


def _points_path(X_WH: np.ndarray, hand_q: np.ndarray, links, spacing: float) -> np.ndarray:
    """(K, N, 3) world points of the chosen links for K hand poses X_WH (K, 4, 4) and joints (K, 8)."""
    pts = hand_surface_points(spacing)
    X_HB = hand_link_poses(hand_q)
    out = []
    for name in _links(links):
        X_WB = X_WH @ X_HB[name]
        out.append(np.einsum("kij,nj->kni", X_WB[:, :3, :3], pts[name]) + X_WB[:, None, :3, 3])
    return np.concatenate(out, axis=1)


def hand_points_W(X_WH: np.ndarray, hand_q: np.ndarray, links=None,
                  spacing: float = DEFAULT_SPACING_M) -> np.ndarray:
    """p_W (N, 3) = X_WH X_HB(q) p_B for the surface samples p_B of the chosen links (default: all of
    :data:`HAND_LINKS`, in that order) at hand pose X_WH (4, 4) and joint angles hand_q (8,)."""
    X = np.asarray(X_WH, dtype=float).reshape(1, 4, 4)
    q = np.asarray(hand_q, dtype=float).reshape(1, len(JOINT_NAMES))
    return _points_path(X, q, links, spacing)[0]


# ----------------------------------------------------------------------------------------------
# Swept paths.


def voxel_dedup(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point (the first) per cubic voxel of side ``voxel`` (m) of the lattice voxel * Z^3."""
    if len(points) == 0:
        return points.reshape(0, 3)
    keys = np.floor(points / voxel).astype(np.int64)
    keys -= keys.min(axis=0)
    dims = keys.max(axis=0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)
    return points[np.sort(first)]


def _interpolator(X_WH_path: np.ndarray, hand_q_path: np.ndarray):
    """s in [0, K-1] -> (X_WH (m, 4, 4), q (m, 8)): piecewise lerp / slerp between path samples."""
    K = len(X_WH_path)
    rots = Rotation.from_matrix(X_WH_path[:, :3, :3])
    rel = (rots[:-1].inv() * rots[1:]).as_rotvec() if K > 1 else np.zeros((0, 3))

    def at(s: np.ndarray):
        k = np.minimum(np.floor(s).astype(int), max(K - 2, 0))
        a = (s - k)[:, None]
        if K == 1:
            return np.repeat(X_WH_path, len(s), axis=0), np.repeat(hand_q_path, len(s), axis=0)
        X = np.zeros((len(s), 4, 4))
        X[:, :3, :3] = (rots[k] * Rotation.from_rotvec(a * rel[k])).as_matrix()
        X[:, :3, 3] = (1 - a) * X_WH_path[k, :3, 3] + a * X_WH_path[k + 1, :3, 3]
        X[:, 3, 3] = 1.0
        return X, (1 - a) * hand_q_path[k] + a * hand_q_path[k + 1]

    return at


def swept_points(X_WH_path: np.ndarray, hand_q_path: np.ndarray, links=None,
                 max_step: float = DEFAULT_MAX_STEP_M, spacing: float = DEFAULT_SPACING_M) -> np.ndarray:
    """p_W (M, 3): samples of the volume swept by the chosen links' surface points along the path
    (X_WH_path (K, 4, 4), hand_q_path (K, 8)), densified so that no point moves more than ``max_step``
    (m) between consecutive configurations, deduplicated to one point per voxel of side ``max_step``.
    """
    X_path = np.asarray(X_WH_path, dtype=float).reshape(-1, 4, 4)
    q_path = np.asarray(hand_q_path, dtype=float).reshape(len(X_path), len(JOINT_NAMES))
    at = _interpolator(X_path, q_path)
    return _densify(lambda s: _points_path(*at(s), links, spacing), len(X_path), max_step)


def sweep_rigid_points(points_B: np.ndarray, X_WB_path: np.ndarray,
                       max_step: float = DEFAULT_MAX_STEP_M) -> np.ndarray:
    """As :func:`swept_points` for any rigid point set points_B (N, 3) carried along X_WB_path (K, 4, 4)."""
    X_path = np.asarray(X_WB_path, dtype=float).reshape(-1, 4, 4)
    pts = np.asarray(points_B, dtype=float).reshape(-1, 3)
    at = _interpolator(X_path, np.zeros((len(X_path), 1)))

    def sample(s):
        X, _ = at(s)
        return np.einsum("kij,nj->kni", X[:, :3, :3], pts) + X[:, None, :3, 3]

    return _densify(sample, len(X_path), max_step)


def _densify(sample, K: int, max_step: float) -> np.ndarray:
    """Refine the path parameter s in [0, K-1] until consecutive samples of every point are at most
    ``max_step`` apart, then voxel-deduplicate all samples. ``sample(s (m,)) -> (m, N, 3)``."""
    s = np.arange(K, dtype=float)
    P = sample(s)
    for _ in range(20):
        if len(s) < 2:
            break
        step = np.linalg.norm(P[1:] - P[:-1], axis=2).max(axis=1)
        bad = np.nonzero(step > max_step)[0]
        if len(bad) == 0:
            break
        pieces = np.ceil(step[bad] / max_step).astype(int)  # split each bad interval this many ways
        new_s = np.concatenate([s[b] + (s[b + 1] - s[b]) * np.arange(1, m) / m
                                for b, m in zip(bad, np.maximum(pieces, 2))])
        s_all = np.concatenate([s, new_s])
        order = np.argsort(s_all, kind="stable")
        P = np.concatenate([P, sample(new_s)])[order]
        s = s_all[order]
    else:
        raise RuntimeError("swept_points: path refinement did not converge")
    return voxel_dedup(P.reshape(-1, 3), max_step)


# ----------------------------------------------------------------------------------------------
# Sensing surfaces of the binary pads.

#: Spacing (m) of the samples of a pad's sensing surface (:func:`pad_surface_points`).
PAD_SURFACE_SPACING_M = 0.008


@lru_cache(maxsize=32)
def _pad_surface_points(sensor_name: str, spacing: float) -> np.ndarray:
    sensor = B.sensor_by_name(sensor_name)
    if sensor.kind != "pad":
        raise ValueError(f"{sensor_name!r} is a {sensor.kind} sensor, not a pad")
    (prim,) = [p for p in B.HAND_PRIMITIVES if p.body == sensor.body and p.name == sensor.geometry[0]]
    pts = primitive_surface_points(prim, spacing)
    pts = pts[np.abs((pts - sensor.p_BC) @ sensor.n_B) < 1e-9]
    pts.setflags(write=False)
    return pts


def pad_surface_points(sensor_name: str, spacing: float = PAD_SURFACE_SPACING_M) -> np.ndarray:
    """points_B (n, 3): samples of a pad's sensing surface in its link frame B, about ``spacing`` apart.

    The sensing surface is the face of the pad's collision primitive that contains the sensor's reported
    centre ``p_BC`` and faces along its normal ``n_B``: ``{p in face : (p - p_BC) . n_B = 0}`` (the outer
    face of a finger pad, the top disc of the palm pad). A pad says "contact somewhere on me", so this is
    where the object's surface must be when it is on. Read-only, memoised."""
    return _pad_surface_points(str(sensor_name), float(spacing))


def pad_surface_points_W(sensor_name: str, X_WH: np.ndarray, hand_q: np.ndarray,
                         spacing: float = PAD_SURFACE_SPACING_M) -> np.ndarray:
    """p_W (n, 3) = X_WH X_HB(q) p_B for the samples p_B of :func:`pad_surface_points`, at hand pose X_WH
    (4, 4) and joint angles hand_q (8,)."""
    sensor = B.sensor_by_name(sensor_name)
    X_WB = np.asarray(X_WH, dtype=float) @ hand_link_poses(hand_q)[sensor.body][0]
    return pad_surface_points(sensor_name, spacing) @ X_WB[:3, :3].T + X_WB[:3, 3]

"""Goal sets and risk (section III-C, III-D.2).

``W_G(w_hat)`` is the set of object poses ``w`` at which executing the goal WRT instantiated at ``w_hat``,
``tau*(w_hat)``, yields a goal grasp. With the hand at ``X_WH = X_WO(w_hat) X_OH*`` and the object at ``w``,
the hand-object pose is ``X_OH = X_WO(w)^-1 X_WO(w_hat) X_OH*``; ``w`` is in ``W_G(w_hat)`` when that grasp is
inside the goal region. The risk of the final grasp is the belief mass outside:

``rho(tau*(w_hat), b) = 1 - sum_{w in W_G(w_hat)} b(w)``,

and a decision procedure commits to ``w_hat = w_hat(b)``, the MAP pose.

A cell stands for all the poses in it, not only its centre: where the goal region is about as small as a cell
(the paper's cup and tea box; here also the pitcher's handle) counting a cell as in or out by its centre
alone makes the risk too low. :func:`goal_fraction` therefore gives each cell the fraction of its poses
(uniform within the cell, sampled at ``n^3`` points) that lie in ``W_G(w_hat)``, and the risk is

``rho(tau*(w_hat), b) = 1 - sum_w b(w) |w ∩ W_G(w_hat)| / |w|``.

For an object with an ``n``-fold symmetry ``S_k`` (:mod:`wrt_drake.task.goal`) the object at ``w`` is the
object at ``w S_k``, so ``W_G(w_hat) = {w : w S_k in W_G^1(w_hat) for some k}``, ``W_G^1`` the set without
the symmetry.

A belief with a remainder (the mass ``r`` outside its fine window, on a coarse grid: see
:mod:`wrt_drake.belief.grid`) cannot place that mass in ``W_G``, whose regions are a few millimetres across:
the risk counts it as failure,

``rho(tau*(w_hat), b) = r + (1 - r) (1 - sum_w b_V(w) |w ∩ W_G(w_hat)| / |w|)``.

The lookahead search values WRTs on the window part alone; ``r + (1 - r) rho`` is increasing in ``rho``, so
its choice is the same.

A goal region with a measured success map ``P_s`` (:mod:`wrt_drake.objects.success_map`) replaces the 0/1
indicator of ``W_G`` by the probability that the goal grasp succeeds at each displacement:

``rho(tau*(w_hat), b) = 1 - sum_w b(w) (1 / |w|) int_w P_s(e(w', w_hat)) dw'``,

the cell average taken at the same ``n^3`` sub-samples (for an ``n``-fold symmetric object the most of
``P_s`` over the turned poses ``w S_k``, whose maps do not overlap).
"""

from __future__ import annotations


from dataclasses import replace

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.task.goal import GoalRegion, inside_shape


#: Sub-samples per axis of a cell in :func:`goal_fraction`.
CELL_SAMPLES = 5
#: Sub-samples per axis with a success map (at most): ``P_s`` is trilinear between its lattice points, and the
#: mean of a multilinear function over a box is its value at the centre, so 3 per axis average it as well as 5
#: (measured on the pitcher's map: cell sums within 0.3 % on the high grid, 0.02 % on the fine window) at a
#: fifth of the cost (0.2 s instead of 1.8 s on the fine window, which a WAM decision scores 40 times).
MAP_CELL_SAMPLES = 3
#: Cells whose sub-samples a success map reads at a time (bounds the memory of :func:`goal_fraction`).
MAP_CHUNK_CELLS = 4096


def goal_set(grid: PoseGrid, w_hat, region: GoalRegion) -> np.ndarray:
    """Boolean mask of the cells ``w`` whose canonical pose (centre) is in ``W_G(w_hat)``."""
    return in_goal_set(grid.poses(), w_hat, region)


def goal_fraction(grid: PoseGrid, w_hat, region: GoalRegion, samples: int = CELL_SAMPLES) -> np.ndarray:
    """For every cell, the fraction of its poses in ``W_G(w_hat)``: the poses ``w_bar + (u + 1/2) / n - 1/2``
    cell widths, ``u = 0..n-1`` on each axis, ``n = samples`` (``samples=1`` is :func:`goal_set`).

    Only cells that can reach into ``W_G`` are sampled: moving a pose by ``delta`` within its cell moves the
    grasp error by at most ``|delta_xy| + (2 |p*| + 2 r + 0.05 m + max_k |t_k|) |delta_theta|`` (``p*`` the
    goal hand position in O, ``r`` the region's furthest reach ``max(|c_x| + x, |c_y| + y)`` along x or y,
    ``t_k`` the translations of a symmetric object's turns, which move ``w S_k`` by ``|t_k| |delta_theta|``
    more than ``w``), so a cell
    whose centre's error moved that much nearer the region's centre on every axis is outside has none of
    its poses inside, and one whose centre's error moved that much further out is inside has all of them
    inside (see :func:`in_goal_set`'s ``margin``).

    With a success map (``region.success_map``) each cell gets the average of ``P_s`` over at most
    :data:`MAP_CELL_SAMPLES` sub-samples per axis instead, for the cells that can reach into the map's lattice box (the others hold 0): see
    the module docstring.
    """
    W = grid.poses()
    half = 0.5 * grid.spacing
    if region.success_map is not None:
        return _map_fraction(W, half, w_hat, region, min(samples, MAP_CELL_SAMPLES))
    grow = _cell_reach(half, region)
    candidates = in_goal_set(W, w_hat, region, margin=(-grow, -grow, -half[2]))
    fraction = np.zeros(W.shape[:-1])
    interior = in_goal_set(W, w_hat, region, margin=(grow, grow, half[2]))
    fraction[interior] = 1.0
    candidates &= ~interior
    ticks = (np.arange(samples) + 0.5) / samples - 0.5
    offsets = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 3) * grid.spacing
    inside = in_goal_set(W[candidates][:, None, :] + offsets[None], w_hat, region)
    fraction[candidates] = inside.mean(axis=1)
    return fraction


def _cell_reach(half: np.ndarray, region: GoalRegion) -> float:
    """How far the grasp error can move within a cell of half-widths ``half`` (see :func:`goal_fraction`)."""
    reach = max(abs(region.center[0]) + region.x, abs(region.center[1]) + region.y)
    # A symmetric object's turned pose w S_k moves by a further |t_k| |delta_theta|.
    turn_reach = max(float(np.hypot(tx, ty)) for tx, ty, _ in region.symmetry_turns())
    lever = 2.0 * float(np.hypot(*region.X_OH[:2, 3])) + 2.0 * reach + 0.05 + turn_reach
    return float(np.hypot(half[0], half[1])) + lever * half[2]


def map_support(region: GoalRegion) -> GoalRegion:
    """The box of the region's success map's lattice as a goal region without a map: outside it ``P_s = 0``."""
    success_map = region.success_map
    hx, hy, ht = success_map.half_extent
    cx, cy, ct = success_map.center
    theta = region.theta if success_map.ignores_theta else ht
    return replace(region, x=hx, y=hy, theta=theta, center=(cx, cy, 0.0 if success_map.ignores_theta else ct),
                   shape="box", success_map=None)


def _map_fraction(W: np.ndarray, half: np.ndarray, w_hat, region: GoalRegion, samples: int) -> np.ndarray:
    """:func:`goal_fraction` with a success map: the cell average of ``P_s`` at the ``samples^3`` sub-samples,
    for the cells that can reach into the map's box (the others hold ``P_s = 0``)."""
    support = map_support(region)
    grow = _cell_reach(half, support)
    candidates = np.flatnonzero(in_goal_set(W, w_hat, support, margin=(-grow, -grow, -half[2])).ravel())
    fraction = np.zeros(W.shape[:-1])
    ticks = (np.arange(samples) + 0.5) / samples - 0.5
    offsets = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 3) * 2.0 * half
    cells, flat = W.reshape(-1, 3), fraction.reshape(-1)
    for start in range(0, len(candidates), MAP_CHUNK_CELLS):
        chosen = candidates[start:start + MAP_CHUNK_CELLS]
        flat[chosen] = success_probability(cells[chosen][:, None, :] + offsets[None], w_hat, region).mean(axis=1)
    return fraction


def success_probability(W: np.ndarray, w_hat, region: GoalRegion) -> np.ndarray:
    """``P_s(e(w, w_hat))`` of the region's success map at each pose ``w`` of ``W`` (..., 3); for an ``n``-fold
    symmetric object the most over the turned poses ``w S_k``."""
    success_map = region.success_map
    centre = np.asarray(region.center, dtype=float)
    best = np.zeros(W.shape[:-1])
    for turn in region.symmetry_turns():
        turned = W if region.symmetry_order == 1 else turned_poses(W, turn)
        d = grasp_offsets(turned, w_hat, region)
        e = np.stack([dk + ck for dk, ck in zip(d, centre)], axis=-1)
        best = np.maximum(best, success_map(e))
    return best


def in_goal_set(W: np.ndarray, w_hat, region: GoalRegion, margin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Whether each pose ``w`` of ``W`` (..., 3) is in ``W_G(w_hat)``. With a ``margin`` ``m = (m_xy, m_xy,
    m_theta)``: for ``m > 0``, whether every grasp error within ``m`` of the pose's (per axis) is in; for
    ``m < 0``, whether some one is. The shapes are convex, symmetric about their centres and shrink as any
    ``|e_k - c_k|`` grows, so both are the one error ``max(|e_k - c_k| + m_k, 0)``.

    The grasp error ``e`` must lie in the region's shape about its centre ``c`` (see
    :class:`~wrt_drake.task.goal.GoalRegion`; a box is ``|e - c| <= (x, y, theta)``). For an ``n``-fold
    symmetric object, whether that holds for some turned pose ``w S_k``.
    """
    if region.symmetry_order == 1:
        return _in_goal_set_unturned(W, w_hat, region, margin)
    inside = np.zeros(W.shape[:-1], dtype=bool)
    for tx, ty, angle in region.symmetry_turns():
        inside |= _in_goal_set_unturned(turned_poses(W, (tx, ty, angle)), w_hat, region, margin)
    return inside


def turned_poses(W: np.ndarray, turn) -> np.ndarray:
    """The planar poses ``w S`` (..., 3) of the poses ``w`` of ``W`` composed with ``S = (tx, ty, angle)``
    (expressed in each pose's own frame): ``p_w + R(theta_w) t``, ``theta_w + angle``."""
    tx, ty, angle = turn
    c, s = np.cos(W[..., 2]), np.sin(W[..., 2])
    return np.stack([W[..., 0] + c * tx - s * ty, W[..., 1] + s * tx + c * ty, W[..., 2] + angle], axis=-1)


def _in_goal_set_unturned(W: np.ndarray, w_hat, region: GoalRegion, margin) -> np.ndarray:
    d = grasp_offsets(W, w_hat, region)
    half = (region.x, region.y) if region.symmetric else (region.x, region.y, region.theta)
    u = np.stack([np.maximum(np.abs(dk) + mk, 0.0) / hk for dk, mk, hk in zip(d, margin, half)], -1)
    return inside_shape(u, region.exponent)


def grasp_offsets(W: np.ndarray, w_hat, region: GoalRegion) -> tuple:
    """The grasp error of every pose ``w`` of ``W`` minus the region's centre: ``(ex - c_x, ey - c_y)`` for a
    symmetric object, also ``etheta - c_theta`` otherwise.

    For planar poses the grasp error reduces to planar algebra: the hand's goal position ``p*`` (x, y of
    ``X_OH*``) and heading move with ``w_hat``, and are seen from ``w``.
    """
    xh, yh, th = (float(v) for v in w_hat)
    cx, cy, ct = (float(v) for v in region.center)
    p_goal = region.X_OH[:2, 3]
    # The hand's goal position in world when instantiated at w_hat, then in the frame of each cell's pose.
    c, s = np.cos(th), np.sin(th)
    p_W = np.array([xh + c * p_goal[0] - s * p_goal[1], yh + s * p_goal[0] + c * p_goal[1]])
    dx, dy = p_W[0] - W[..., 0], p_W[1] - W[..., 1]
    cw, sw = np.cos(W[..., 2]), np.sin(W[..., 2])
    px, py = cw * dx + sw * dy, -sw * dx + cw * dy            # actual hand position in O of the cell
    dtheta = poses.wrap_angle(th - W[..., 2])                 # actual minus goal heading, about O's z
    if region.symmetric:
        # Remove the rotation about O's axis (every turn of the goal is a goal): compare radii and heights.
        cr, sr = np.cos(-dtheta), np.sin(-dtheta)
        ex, ey = cr * px - sr * py - p_goal[0], sr * px + cr * py - p_goal[1]
        return ex - cx, ey - cy
    # Non-symmetric: the planar displacement X_err = X_OH X_OH*^-1, whose translation is p - R(dtheta) p*.
    cd, sd = np.cos(dtheta), np.sin(dtheta)
    ex = px - (cd * p_goal[0] - sd * p_goal[1])
    ey = py - (sd * p_goal[0] + cd * p_goal[1])
    return ex - cx, ey - cy, dtheta - ct


def risk(belief: Belief, region: GoalRegion, w_hat=None) -> float:
    """``rho(tau*(w_hat), b)``: the probability that the goal WRT at ``w_hat`` (default: the MAP) fails; the
    belief's remainder mass counts as failure (see the module docstring)."""
    w_hat = belief.map_pose() if w_hat is None else w_hat
    in_window = float(max(0.0, 1.0 - np.sum(belief.p * goal_fraction(belief.grid, w_hat, region))))
    r = belief.remainder_mass
    return float(min(1.0, r + (1.0 - r) * in_window))


"""The transition of a belief on a fine window with a remainder (:mod:`wrt_drake.belief.grid`): the mixture
``(1 - r) b_V + b_R`` moves part by part, and a bump may push the window's mass out of the window.

``T(b) = (1 - r) T(b_V) + T(b_R)`` (the transition is linear). The remainder moves on its own coarse grid
with :func:`~wrt_drake.belief.transition.predict_contact`. The window part moves on the window's lattice
extended by a margin on every side (:func:`padded_grid`), wide enough for the bump's push plus one standard
deviation of it: the part that lands in the window stays there, the part that lands in the margin is
folded into the remainder (each margin cell's mass to the remainder cell containing its centre). So a push
out of the window leaves the object's probability where the bump model puts it, outside the window, rather
than piling it up on the window's edge, and the observations can then find it there. The margin's own edge
clamps (the transition's rule at every grid's edge): the far tails of the bump land at the margin's edge,
in the remainder all the same, so no mass is lost.
"""

from __future__ import annotations

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import Belief, PoseGrid, Remainder
from wrt_drake.belief.refinement import fold
from wrt_drake.belief.transition import (POSE_METRIC_M_PER_RAD, BumpModel, ReorientationModel, bump_targets,
                                         predict_contact, predict_reorientation)

#: The margin covers the bump's push plus this many of its standard deviations (the tails beyond land on the
#: margin's edge: in the remainder all the same, a little nearer the window than the model puts them).
MARGIN_SIGMAS = 1.0
#: Margins are rounded up to a multiple of this many cells (fewer distinct grids, so the caches are reused).
MARGIN_QUANTUM = 4
#: A window holding less than this fraction of the mass is given up: the belief becomes its remainder.
EMPTY_WINDOW = 1e-12


def padded_grid(grid: PoseGrid, pad) -> PoseGrid:
    """``grid``'s lattice with ``pad = (px, py, pt)`` more cells on each side of each axis (same cells)."""
    pad = np.asarray(pad, dtype=int)
    return PoseGrid(center=grid.center, half_extent=tuple(np.asarray(grid.half_extent) + pad * grid.spacing),
                    shape=tuple(int(v) for v in np.asarray(grid.shape) + 2 * pad))


def bump_margin(belief: Belief, com_O: np.ndarray, points_W: np.ndarray, normals_W: np.ndarray,
                model: BumpModel) -> tuple[int, int, int]:
    """Cells of margin per axis: the bump's translation (the same for every cell) and largest rotation (over
    the cells with mass) plus ``MARGIN_SIGMAS`` of ``sigma_bump`` (and of ``sigma_stay``), in ``d_p`` metres
    (``POSE_METRIC_M_PER_RAD`` for theta); rounded up to ``MARGIN_QUANTUM``. Theta's margin stops short of
    the whole circle."""
    grid = belief.grid
    W = grid.poses()
    targets = bump_targets(grid, com_O, points_W, normals_W, model)
    shift = np.abs(targets[0, 0, 0, :2] - W[0, 0, 0, :2])
    turn = np.abs(poses.wrap_angle(targets[..., 2] - W[..., 2]))[belief.p > 0]
    sigma = MARGIN_SIGMAS * max(model.sigma_bump, model.sigma_stay)
    reach = np.array([shift[0] + sigma, shift[1] + sigma, float(turn.max(initial=0.0)) + sigma / POSE_METRIC_M_PER_RAD])
    pad = np.ceil(np.ceil(reach / grid.spacing) / MARGIN_QUANTUM).astype(int) * MARGIN_QUANTUM
    room = int(np.floor((np.pi - grid.half_extent[2]) / grid.spacing[2])) - 1
    pad[2] = 0 if grid.wraps else max(0, min(int(pad[2]), room))
    return int(pad[0]), int(pad[1]), int(pad[2])


def predict_contact_mixture(belief: Belief, com_O: np.ndarray, points_W: np.ndarray, normals_W: np.ndarray,
                            model: BumpModel, outside: PoseGrid | None) -> Belief:
    """``sum_w Pr(w' | w, a) b(w)`` for a belief with (or that may gain) a remainder on ``outside`` (see the
    module docstring); ``outside`` None: the window has nowhere to push mass to, and moves on its own grid."""
    r = belief.remainder_mass
    window_part = Belief(belief.grid, belief.p)
    if outside is None:
        window, ring = predict_contact(window_part, com_O, points_W, normals_W, model).p, None
    else:
        pad = bump_margin(window_part, com_O, points_W, normals_W, model)
        big = padded_grid(belief.grid, pad)
        block = tuple(slice(k, k + n) for k, n in zip(pad, belief.grid.shape))
        spread = np.zeros(big.shape)
        spread[block] = belief.p
        moved = predict_contact(Belief(big, spread), com_O, points_W, normals_W, model).p
        window = moved[block].copy()
        moved[block] = 0.0
        ring = fold(moved, big, outside)
    q = None
    if belief.remainder is not None:
        rem = belief.remainder
        q = r * predict_contact(Belief(rem.grid, rem.p), com_O, points_W, normals_W, model).p
        outside = rem.grid
    if ring is not None:
        q = (1.0 - r) * ring if q is None else q + (1.0 - r) * ring
    if q is None:
        return Belief(belief.grid, window)
    window = (1.0 - r) * window
    if not window.sum() > EMPTY_WINDOW * q.sum():  # (nearly) everything was pushed out: the belief is the remainder
        return Belief(outside, q + fold(window, belief.grid, outside))
    return Belief.mixture(belief.grid, window, outside, q)


def predict_reorientation_mixture(belief: Belief, com_O: np.ndarray, model: ReorientationModel) -> Belief:
    """The three-mode turn of each part on its own grid (a window's turned mass is clamped to it, as on any
    grid)."""
    turned = predict_reorientation(Belief(belief.grid, belief.p), com_O, model)
    if belief.remainder is None:
        return turned
    rem = belief.remainder
    q = rem.mass * predict_reorientation(Belief(rem.grid, rem.p), com_O, model).p
    return Belief(belief.grid, turned.p, Remainder(rem.grid, q))

"""Calibrating a goal set against what the robot actually grasps.

The risk (section III-C) counts the belief mass inside ``W_G(w_hat)`` as success: every grasp displacement
``X_err = e = (ex, ey, etheta)`` inside the region must really give a held grasp. The region is a ball of
the ``p``-norm of the offsets from a centre ``c``, each divided by its half-width ``h_k``
(:class:`~wrt_drake.task.goal.GoalRegion`): a ``box`` (``p = inf``), an ``ellipsoid`` (2) or a ``diamond``
(1). Where errors add up (a turn of the object moves the grasp point too), the success region is closer to a
diamond than to a box, and a box inside it holds a fraction of it; where they do not, a box does.

:func:`calibrate_tolerance`, with a success oracle ``succeeds(e) -> bool`` (the goal WRT run with the hand
displaced by ``e`` from the goal grasp, in the object frame; whether the grasp was held when lifted):

* **axes**: each end of each axis, starting at ``+-grow`` times the given half-widths, is shrunk towards
  zero by ``shrink`` until it succeeds with the other components zero (an offset that fails alone cannot be
  fixed by shrinking the others). The ends need not be symmetric: a guarded approach forgives an object
  further away more than one nearer. They give ``c = (lower + upper) / 2`` and ``h = (upper - lower) / 2``.
* **shape**: the largest of box, ellipsoid, diamond whose *check points* all succeed: the ball's vertices
  ``c +- h_k``, its edge points (two axes at ``+-h (1/2)^(1/p)``) and its diagonal points (all axes at
  ``+-h (1/n)^(1/p)``, ``n`` the axes that matter);
* **shrink**: if even the diamond fails somewhere, the half-widths that matter are shrunk by ``shrink``
  (axis ``k`` matters for a failing point if the point succeeds with its ``k``-th component at ``c_k``; if no
  axis does alone, all the point's axes matter), at most ``max_rounds`` times.

A rotationally symmetric goal ignores ``etheta`` (``n = 2``). The result records every oracle call, so a
report can show which points failed. The check points are necessary, not sufficient (the success region
need not be convex); ``tests/test_goal_regions.py`` runs the bundled objects' goal sets at 0.9 of their
check points in physics.

**A success map** (:mod:`wrt_drake.objects.success_map`) measures instead of inscribing: :func:`map_lattice`
lays a lattice of ``N`` points per axis over the inscribed set's centre ``+- 3`` times its half-widths
(:data:`MAP_SCALE`; x and y only for a rotationally symmetric goal), :func:`measure_outcomes` runs the oracle
at each point, and :func:`~wrt_drake.objects.success_map.success_map_from_outcomes` smooths the 0/1 outcomes into
``P_s``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from wrt_drake.task.goal import SHAPE_EXPONENTS
from wrt_drake.objects.success_map import lattice_axes


SHAPES = ("box", "ellipsoid", "diamond")
#: A success map's lattice spans the inscribed goal set's centre +- this many times its half-widths.
MAP_SCALE = 3.0


@dataclass
class Calibration:
    """The outcome: the original half-widths ``(x_m, y_m, theta_rad)``, the axis ends ``lower`` and ``upper``,
    the region's ``center``, half-widths ``calibrated`` and ``shape``, whether every check point of it
    succeeds, and each oracle call ``(e, succeeded)`` in order."""

    original: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    center: np.ndarray
    calibrated: np.ndarray
    shape: str
    holds: bool
    trials: list = field(default_factory=list)

    @property
    def failures(self) -> list:
        return [e for e, ok in self.trials if not ok]


def corners(half_widths, symmetric: bool, center=(0.0, 0.0, 0.0)) -> list[np.ndarray]:
    """The corners ``e`` of the box ``|e_i - center_i| <= half_widths_i`` (``etheta`` at the centre's when
    ``symmetric``)."""
    return _ball_points(center, half_widths, np.inf, (0, 1) if symmetric else (0, 1, 2), sizes=(None,))


def check_points(center, half_widths, shape: str, symmetric: bool) -> list[np.ndarray]:
    """The points of the ball ``shape`` about ``center`` that :func:`calibrate_tolerance` checks: its
    vertices, edge points and diagonal points (see the module docstring); theta stays at the centre's when
    ``symmetric``."""
    dims = (0, 1) if symmetric else (0, 1, 2)
    return _ball_points(center, half_widths, SHAPE_EXPONENTS[shape], dims, sizes=range(1, len(dims) + 1))


def _ball_points(center, half_widths, exponent: float, dims, sizes) -> list[np.ndarray]:
    """For each ``size`` (None: all of ``dims``), every choice of that many axes and every sign: the centre
    moved along those axes by ``+-h_k (1 / size)^(1 / exponent)`` (on the ball's surface)."""
    c, h = np.asarray(center, dtype=float), np.asarray(half_widths, dtype=float)
    points = []
    for size in sizes:
        size = len(dims) if size is None else size
        scale = 1.0 if np.isinf(exponent) else (1.0 / size) ** (1.0 / exponent)
        for axes in itertools.combinations(dims, size):
            for signs in itertools.product((-1.0, 1.0), repeat=size):
                e = c.copy()
                e[list(axes)] += np.asarray(signs) * scale * h[list(axes)]
                points.append(e)
    return points


def calibrate_tolerance(half_widths, succeeds: Callable[[np.ndarray], bool], symmetric: bool = False,
                        shrink: float = 0.8, max_rounds: int = 8, progress=None, grow: float = 1.0) -> Calibration:
    """Find the goal set's centre, half-widths and shape inside ``+-grow * half_widths`` (``(x_m, y_m,
    theta_rad)``) at whose check points ``succeeds`` holds (see the module docstring). ``progress(message)``,
    if given, is told about every step."""
    if not 0.0 < shrink < 1.0:
        raise ValueError(f"shrink must be in (0, 1), got {shrink}")
    if not grow >= 1.0:
        raise ValueError(f"grow must be at least 1, got {grow}")
    original = np.asarray(half_widths, dtype=float).copy()
    if original.shape != (3,) or np.any(original <= 0) or not np.all(np.isfinite(original)):
        raise ValueError(f"half_widths must be three positive numbers, got {half_widths!r}")
    memo: dict[tuple, bool] = {}
    trials: list = []

    def ok(e: np.ndarray) -> bool:
        key = tuple(np.round(e, 9))
        if key not in memo:
            memo[key] = bool(succeeds(e.copy()))
            trials.append((e.copy(), memo[key]))
        return memo[key]

    def say(message: str):
        if progress is not None:
            progress(message)

    lower, upper = -grow * original, grow * original
    dims = (0, 1) if symmetric else (0, 1, 2)
    for k in dims:
        for end in (lower, upper):
            for _ in range(max_rounds):
                if ok(np.where(np.arange(3) == k, end[k], 0.0)):
                    break
                end[k] *= shrink
                say(f"axes: {'xyt'[k]} = {end[k] / shrink:.4g} fails alone; shrinking that end to {end[k]:.4g}")
    center, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
    if symmetric:
        center[2], half[2] = 0.0, original[2]
    for shape in SHAPES:
        failed = [e for e in check_points(center, half, shape, symmetric) if not ok(e)]
        say(f"shape: {shape} at the axis ends: {len(failed)} check point(s) fail")
        if not failed:
            return Calibration(original, lower, upper, center, half, shape, True, trials)
    for _ in range(max_rounds):
        failed = [e for e in check_points(center, half, "diamond", symmetric) if not ok(e)]
        if not failed:
            break
        mattering: set[int] = set()
        for e in failed:
            moved = [k for k in dims if e[k] != center[k]]
            alone = [k for k in moved if ok(np.where(np.arange(3) == k, center, e))]
            mattering.update(alone or moved)
        for k in sorted(mattering):
            half[k] *= shrink
        say(f"shrink: {len(failed)} diamond point(s) fail; shrinking {''.join('xyt'[k] for k in sorted(mattering))}")
    holds = all(ok(e) for e in check_points(center, half, "diamond", symmetric))
    return Calibration(original, lower, upper, center, half, "diamond", holds, trials)


def map_lattice(center, half_widths, symmetric: bool, points: int, scale: float = MAP_SCALE,
                extent=None) -> list[np.ndarray]:
    """The lattice a success map is measured on: ``points`` per axis spanning ``center +- scale *
    half_widths`` (``(x_m, y_m, theta_rad)``; the inscribed goal set's centre and half-widths), or ``center +-
    extent`` when given; one point along theta (at 0) when ``symmetric``."""
    if points < 3:
        raise ValueError(f"a success map needs at least 3 points per axis, got {points}")
    half = scale * np.asarray(half_widths, dtype=float) if extent is None else np.asarray(extent, dtype=float)
    if half.shape != (3,) or np.any(half <= 0) or not np.all(np.isfinite(half)):
        raise ValueError(f"a success map's half-extent must be three positive numbers, got {half!r}")
    center = np.asarray(center, dtype=float).copy()
    counts = (points, points, 1 if symmetric else points)
    if symmetric:
        center[2] = 0.0
    return lattice_axes(center, half, counts)


def measure_outcomes(axes, succeeds: Callable[[np.ndarray], bool], known: dict | None = None,
                     on_outcome=None) -> np.ndarray:
    """The 0/1 outcome of ``succeeds(e)`` at every point ``e`` of the lattice ``axes``, in C order of the flat
    index. ``known``: outcomes already measured, ``{flat index: 0 or 1}`` (a resumed run), not measured again;
    ``on_outcome(flat_index, outcome)``, if given, is called after each new measurement."""
    shape = tuple(len(a) for a in axes)
    outcomes = np.zeros(int(np.prod(shape)))
    known = dict(known or {})
    for flat in range(len(outcomes)):
        if flat in known:
            outcomes[flat] = float(known[flat])
            continue
        index = np.unravel_index(flat, shape)
        e = np.array([float(axes[k][index[k]]) for k in range(3)])
        outcomes[flat] = 1.0 if succeeds(e) else 0.0
        if on_outcome is not None:
            on_outcome(flat, int(outcomes[flat]))
    return outcomes.reshape(shape)

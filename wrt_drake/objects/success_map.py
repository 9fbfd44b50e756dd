"""A measured success map ``P_s(e)``: the probability that the goal grasp, displaced by ``e``, succeeds.

The inscribed goal set ``W_G`` of :mod:`wrt_drake.task.goal_calibration` is a box, ellipsoid or diamond whose
check points all succeed: displacements outside it mostly still succeed, so a risk counting every pose outside
it as failure overstates failure wherever the belief is wider than ``W_G``. A success map replaces the set's
0/1 indicator by a probability: the risk becomes

``rho(b) = 1 - sum_w b(w) P_s(e(w, w_hat))``,

``e(w, w_hat) = (ex, ey, etheta)`` the displacement of the grasp (in O) when the goal WRT instantiated at
``w_hat`` meets the object at ``w`` (:func:`wrt_drake.planning.risk.grasp_offsets`).

``P_s`` is stored on a regular lattice of displacements: ``n_k`` points per axis from ``lower_k`` at spacing
``h_k`` (``e_k = lower_k + i h_k``, ``i = 0..n_k-1``), and read by trilinear interpolation between the eight
lattice points around ``e``; it is 0 outside the lattice's box. A rotationally symmetric object ignores
``etheta``: its lattice has one point on that axis, and the map is bilinear in ``(ex, ey)``.

How the lattice values are measured (``wrt-drake calibrate-goal --map``, :func:`smooth_outcomes`): the goal
WRT is run in physics at every lattice point, giving outcomes ``s_i`` in {0, 1}; the map holds their
neighbour average ``P_i = (6 s_i + sum_{j ~ i} s_j) / (6 + |{j ~ i}|)`` over the face neighbours ``j`` of
``i`` on the lattice (up to 6; fewer on its faces): a point's own outcome weighs as much as all its
neighbours together. A lattice a few millimetres apart cannot say where between two points of different
outcome the boundary lies; the average makes the points next to it less than certain (a success with two
failing neighbours: 10/12), and one point whose outcome differs from all six neighbours (a physics
outlier) counts for one half. An interior of successes stays at 1, an exterior of failures at 0; trilinear
interpolation then ramps across the cells the boundary crosses. (A self-weight of 2 made the pitcher's
``P_s(0)`` 0.92, and so the risk of a belief on one cell about 0.08: the threshold of 0.1 out of reach for
any spread at all; 6 gives 0.95.)

This module imports only numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: The weight of a point's own outcome in :func:`smooth_outcomes` (each face neighbour's weighs 1).
SELF_WEIGHT = 6.0


@dataclass(frozen=True, eq=False)
class SuccessMap:
    """``P_s`` on the lattice ``e_k = lower_k + i spacing_k``, ``i = 0..values.shape[k]-1`` (x, y in m, theta in
    rad); ``values`` in [0, 1]. One point along theta (``values.shape[2] == 1``): theta is ignored (a
    rotationally symmetric object). ``outcomes``: the 0/1 physics outcomes the values were smoothed from
    (optional, for reports and tests); ``info``: free-form provenance (object, robot, how measured)."""

    lower: tuple[float, float, float]
    spacing: tuple[float, float, float]
    values: np.ndarray
    outcomes: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        values = np.asarray(self.values, dtype=float)
        if values.ndim != 3 or min(values.shape) < 1:
            raise ValueError(f"a success map's values must be a 3-d lattice, got shape {values.shape}")
        if not np.all(np.isfinite(values)) or values.min() < 0.0 or values.max() > 1.0:
            raise ValueError("a success map's values must be probabilities in [0, 1]")
        for k, (n, h) in enumerate(zip(values.shape, self.spacing)):
            if n > 1 and not (np.isfinite(h) and h > 0.0):
                raise ValueError(f"a success map's spacing along {'xyt'[k]} must be > 0, got {h}")
        if values.shape[0] < 2 or values.shape[1] < 2:
            raise ValueError(f"a success map needs at least 2 points along x and y, got {values.shape}")
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "lower", tuple(float(v) for v in self.lower))
        object.__setattr__(self, "spacing", tuple(float(v) for v in self.spacing))

    @property
    def ignores_theta(self) -> bool:
        """Whether theta is ignored (one lattice point along it)."""
        return self.values.shape[2] == 1

    @property
    def upper(self) -> tuple[float, float, float]:
        """The lattice's last point on each axis."""
        return tuple(lo + (n - 1) * h for lo, n, h in zip(self.lower, self.values.shape, self.spacing))

    @property
    def center(self) -> tuple[float, float, float]:
        """The middle of the lattice's box."""
        return tuple(0.5 * (lo + up) for lo, up in zip(self.lower, self.upper))

    @property
    def half_extent(self) -> tuple[float, float, float]:
        """Half the lattice's box along each axis (0 along an ignored theta)."""
        return tuple(0.5 * (up - lo) for lo, up in zip(self.lower, self.upper))

    def axes(self) -> list[np.ndarray]:
        """The lattice's coordinates along x, y, theta."""
        return [lo + h * np.arange(n) for lo, h, n in zip(self.lower, self.spacing, self.values.shape)]

    def __call__(self, e: np.ndarray) -> np.ndarray:
        """``P_s(e)`` for displacements ``e`` (..., 3) (or (..., 2) when theta is ignored): trilinear
        interpolation of the lattice values, 0 outside the lattice's box."""
        e = np.asarray(e, dtype=float)
        dims = 2 if self.ignores_theta else 3
        if e.shape[-1] < dims:
            raise ValueError(f"a success map over {dims} axes needs displacements with {dims} components, "
                             f"got {e.shape[-1]}")
        out_shape = e.shape[:-1]
        e = e.reshape(-1, e.shape[-1])
        values = self.values[..., 0] if dims == 2 else self.values
        strides = np.array([int(np.prod(values.shape[k + 1:])) for k in range(dims)])
        flat_values = values.ravel()
        inside = np.ones(len(e), dtype=bool)
        base = np.zeros(len(e), dtype=np.int64)
        frac = []
        for k in range(dims):
            n = values.shape[k]
            u = (e[:, k] - self.lower[k]) / self.spacing[k]
            inside &= (u >= -1e-9) & (u <= n - 1 + 1e-9)
            np.clip(u, 0.0, n - 1, out=u)
            i = np.minimum(u.astype(np.int64), n - 2)
            base += i * strides[k]
            frac.append(u - i)
        result = np.zeros(len(e))
        for corner in range(1 << dims):
            weight, offset = None, 0
            for k in range(dims):
                bit = (corner >> k) & 1
                factor = frac[k] if bit else 1.0 - frac[k]
                weight = factor if weight is None else weight * factor
                offset += bit * int(strides[k])
            result += weight * flat_values[base + offset]
        result[~inside] = 0.0
        return result.reshape(out_shape)


def lattice_axes(center, half_extent, points) -> list[np.ndarray]:
    """The coordinates along x, y, theta of a lattice of ``points`` (n_x, n_y, n_theta) spanning ``center +-
    half_extent``; one point along an axis sits at its centre."""
    axes = []
    for c, r, n in zip(center, half_extent, points):
        axes.append(np.array([float(c)]) if n == 1 else np.linspace(c - r, c + r, int(n)))
    return axes


def smooth_outcomes(outcomes: np.ndarray) -> np.ndarray:
    """The neighbour average of the 0/1 lattice ``outcomes`` (module docstring): ``(6 s_i + sum_j s_j) /
    (6 + count_j)`` over the face neighbours ``j`` of ``i`` inside the lattice (6: :data:`SELF_WEIGHT`)."""
    s = np.asarray(outcomes, dtype=float)
    total = SELF_WEIGHT * s
    count = np.full(s.shape, SELF_WEIGHT)
    for axis in range(s.ndim):
        if s.shape[axis] < 2:
            continue
        for shift in (1, -1):
            neighbour = np.roll(s, shift, axis=axis)
            valid = np.ones(s.shape, dtype=bool)
            edge = [slice(None)] * s.ndim
            edge[axis] = 0 if shift == 1 else -1
            valid[tuple(edge)] = False
            total += np.where(valid, neighbour, 0.0)
            count += valid
    return total / count


def success_map_from_outcomes(axes, outcomes: np.ndarray, info: dict | None = None) -> SuccessMap:
    """The :class:`SuccessMap` over the lattice ``axes`` (from :func:`lattice_axes`) of the 0/1 physics
    ``outcomes`` (shape ``(len(ax) for ax in axes)``), smoothed by :func:`smooth_outcomes`."""
    outcomes = np.asarray(outcomes, dtype=float)
    if outcomes.shape != tuple(len(a) for a in axes):
        raise ValueError(f"outcomes of shape {outcomes.shape} do not fit a lattice of "
                         f"{tuple(len(a) for a in axes)} points")
    spacing = tuple(float(a[1] - a[0]) if len(a) > 1 else 0.0 for a in axes)
    return SuccessMap(lower=tuple(float(a[0]) for a in axes), spacing=spacing, values=smooth_outcomes(outcomes),
                      outcomes=outcomes, info=dict(info or {}))

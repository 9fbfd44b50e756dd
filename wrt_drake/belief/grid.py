"""The pose grid over ``W = {(x, y, theta)}`` and the belief ``b`` over its cells.

The grid is uniform: ``nx x ny x nt`` cells (default 31 x 31 x 25, the paper's) over
``[x0 - hx, x0 + hx] x [y0 - hy, y0 + hy] x [theta0 - ht, theta0 + ht]``. Each cell ``w`` stands for its
*canonical pose* ``w_bar``, the cell centre (section IV). With ``ht >= pi`` the theta axis covers the circle
and wraps; otherwise it is an interval. The belief is a multinomial over the cells.

A belief on a fine window of the adaptive grid (:mod:`wrt_drake.belief.refinement`) may carry a
**remainder**: the probability of the poses outside the window, kept on a coarser grid (the one the belief
came from) rather than dropped. The belief is then the mixture

``b(w) = (1 - r) b_V(w) + b_R(w)``,  ``r = sum_c b_R(c)``,

``b_V`` (:attr:`Belief.p`, summing to 1) over the window's cells and ``b_R`` (:attr:`Remainder.p`, summing
to ``r``) over the coarse cells. Every statistic of :class:`Belief` (MAP, mean, entropy, samples, ...) is
of the window part ``b_V``; :attr:`Belief.remainder_mass` is ``r``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from wrt_drake import poses

DEFAULT_SHAPE = (31, 31, 25)
#: The paper's two initial uncertainty levels: standard deviations of x (m), y (m), theta (rad).
LOW_UNCERTAINTY = (0.01, 0.01, np.deg2rad(3.0))
HIGH_UNCERTAINTY = (0.05, 0.05, np.deg2rad(30.0))


@dataclass(frozen=True)
class PoseGrid:
    """A uniform grid of planar object poses; see the module docstring."""

    center: tuple[float, float, float]
    half_extent: tuple[float, float, float]
    shape: tuple[int, int, int] = DEFAULT_SHAPE
    xs: np.ndarray = field(init=False, repr=False, compare=False)
    ys: np.ndarray = field(init=False, repr=False, compare=False)
    thetas: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if len(self.shape) != 3 or min(self.shape) < 1:
            raise ValueError(f"grid shape must be three positive counts, got {self.shape}")
        if min(self.half_extent[:2]) <= 0 or self.half_extent[2] <= 0:
            raise ValueError(f"grid half extents must be > 0, got {self.half_extent}")
        object.__setattr__(self, "center", tuple(float(v) for v in self.center))
        half = list(float(v) for v in self.half_extent)
        half[2] = min(half[2], np.pi)
        object.__setattr__(self, "half_extent", tuple(half))
        axes = []
        for c, h, n in zip(self.center, self.half_extent, self.shape):
            axes.append(c - h + (np.arange(n) + 0.5) * (2 * h / n))
        object.__setattr__(self, "xs", axes[0])
        object.__setattr__(self, "ys", axes[1])
        object.__setattr__(self, "thetas", axes[2])

    @staticmethod
    def around(center, sigma, shape=DEFAULT_SHAPE, num_sigma: float = 3.0) -> "PoseGrid":
        """A grid spanning ``num_sigma`` standard deviations each way (theta capped at the full circle)."""
        return PoseGrid(center=tuple(center), half_extent=tuple(num_sigma * np.asarray(sigma, dtype=float)),
                        shape=tuple(shape))

    @property
    def wraps(self) -> bool:
        """Whether theta covers the whole circle (cells at both ends are neighbours)."""
        return self.half_extent[2] >= np.pi - 1e-12

    @property
    def spacing(self) -> np.ndarray:
        """Cell sizes (dx, dy, dtheta)."""
        return np.array([2 * h / n for h, n in zip(self.half_extent, self.shape)])

    @property
    def num_cells(self) -> int:
        return int(np.prod(self.shape))

    def pose(self, index) -> np.ndarray:
        """Canonical pose ``w_bar`` of the cell at ``index = (i, j, k)``."""
        i, j, k = index
        return np.array([self.xs[i], self.ys[j], self.thetas[k]])

    def poses(self) -> np.ndarray:
        """All canonical poses, shape (nx, ny, nt, 3) (a shared read-only array)."""
        return _canonical_poses(self)

    def theta_offset(self, theta) -> np.ndarray:
        """``theta - theta0`` wrapped into [-pi, pi)."""
        return poses.wrap_angle(np.asarray(theta) - self.center[2])

    def index_of(self, w) -> tuple[int, int, int]:
        """The cell containing pose ``w`` (clamped to the grid)."""
        offsets = np.array([w[0] - self.center[0], w[1] - self.center[1], float(self.theta_offset(w[2]))])
        raw = np.floor((offsets + np.asarray(self.half_extent)) / self.spacing).astype(int)
        if self.wraps:
            raw[2] %= self.shape[2]
        return tuple(int(v) for v in np.clip(raw, 0, np.asarray(self.shape) - 1))

    def cell_distance(self, w_a, w_b) -> np.ndarray:
        """|w_a - w_b| per axis in cells (theta wrapped)."""
        d = np.array([w_a[0] - w_b[0], w_a[1] - w_b[1], float(poses.wrap_angle(w_a[2] - w_b[2]))])
        return np.abs(d) / self.spacing


@functools.lru_cache(maxsize=16)
def _canonical_poses(grid: PoseGrid) -> np.ndarray:
    X, Y, T = np.meshgrid(grid.xs, grid.ys, grid.thetas, indexing="ij")
    W = np.stack([X, Y, T], axis=-1)
    W.setflags(write=False)
    return W


class BeliefError(ValueError):
    """A belief that is not a probability distribution over its grid."""


@dataclass(frozen=True)
class Remainder:
    """The part ``b_R`` of a belief outside its fine window, on a coarser ``grid``: ``p`` holds absolute
    probabilities (their sum is the remainder mass ``r < 1``; see the module docstring)."""

    grid: PoseGrid
    p: np.ndarray

    def __post_init__(self):
        p = np.asarray(self.p, dtype=float)
        if p.shape != tuple(self.grid.shape):
            raise BeliefError(f"remainder has shape {p.shape}, its grid has {self.grid.shape}")
        if not np.all(np.isfinite(p)) or np.any(p < 0):
            raise BeliefError("remainder has negative or non-finite entries")
        if not p.sum() < 1.0:
            raise BeliefError(f"remainder holds all the mass ({p.sum()}): the window would be empty")
        object.__setattr__(self, "p", p)

    @property
    def mass(self) -> float:
        """``r = sum_c b_R(c)``."""
        return float(self.p.sum())


class Belief:
    """A probability for every cell of a :class:`PoseGrid`: ``b(w) >= 0`` and ``sum_w b(w) = 1``; with a
    :class:`Remainder`, the window part of the mixture ``(1 - r) b_V + b_R`` (see the module docstring)."""

    def __init__(self, grid: PoseGrid, probabilities: np.ndarray, remainder: Remainder | None = None):
        p = np.asarray(probabilities, dtype=float)
        if p.shape != tuple(grid.shape):
            raise BeliefError(f"belief has shape {p.shape}, grid has {grid.shape}")
        if not np.all(np.isfinite(p)) or np.any(p < 0):
            raise BeliefError("belief has negative or non-finite entries")
        total = p.sum()
        if total <= 0:
            raise BeliefError("belief has no mass")
        self.grid = grid
        self.p = p / total
        #: The mass outside the window, on a coarser grid (None: there is none).
        self.remainder = remainder if remainder is not None and remainder.mass > 0 else None

    @staticmethod
    def mixture(grid: PoseGrid, window_weights: np.ndarray, remainder_grid: PoseGrid | None,
                remainder_weights: np.ndarray | None) -> "Belief":
        """The belief whose window part is ``window_weights`` and whose remainder is ``remainder_weights``,
        both on one (unnormalised) scale: ``b_V = w_V / sum w_V``, ``b_R = w_R / (sum w_V + sum w_R)``."""
        w = np.asarray(window_weights, dtype=float)
        if remainder_weights is None:
            return Belief(grid, w)
        q = np.asarray(remainder_weights, dtype=float)
        window, outside = float(w.sum()), float(q.sum())
        if not window > 0:
            raise BeliefError("belief has no mass in its window")
        return Belief(grid, w, Remainder(remainder_grid, q / (window + outside)))

    @property
    def remainder_mass(self) -> float:
        """``r``: the probability that the object is outside the window (0 without a remainder)."""
        return 0.0 if self.remainder is None else self.remainder.mass

    # ------------------------------------------------------------------ construction
    @staticmethod
    def gaussian(grid: PoseGrid, sigma, mean=None) -> "Belief":
        """Discretised Gaussian: ``b(w) ∝ exp(-1/2 sum_d ((w_bar_d - mu_d) / sigma_d)^2)``, theta wrapped."""
        mean = np.asarray(grid.center if mean is None else mean, dtype=float)
        sx, sy, st = (float(s) for s in sigma)
        gx = np.exp(-0.5 * ((grid.xs - mean[0]) / sx) ** 2)
        gy = np.exp(-0.5 * ((grid.ys - mean[1]) / sy) ** 2)
        gt = np.exp(-0.5 * (poses.wrap_angle(grid.thetas - mean[2]) / st) ** 2)
        return Belief(grid, gx[:, None, None] * gy[None, :, None] * gt[None, None, :])

    @staticmethod
    def uniform(grid: PoseGrid) -> "Belief":
        return Belief(grid, np.ones(grid.shape))

    def copy(self) -> "Belief":
        remainder = None if self.remainder is None else Remainder(self.remainder.grid, self.remainder.p.copy())
        return Belief(self.grid, self.p.copy(), remainder)

    # ------------------------------------------------------------------ statistics
    def map_index(self) -> tuple[int, int, int]:
        """``argmax_w b(w)`` (first maximum in C order)."""
        return tuple(int(v) for v in np.unravel_index(int(np.argmax(self.p)), self.p.shape))

    def map_pose(self) -> np.ndarray:
        """The MAP pose ``w_hat(b)``: the canonical pose of the most probable cell."""
        return self.grid.pose(self.map_index())

    def X_WO_map(self) -> np.ndarray:
        """``X_WO`` of the MAP pose."""
        return poses.planar_pose_matrix(*self.map_pose())

    def marginals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-dimension marginals ``(b(x), b(y), b(theta))``."""
        return self.p.sum(axis=(1, 2)), self.p.sum(axis=(0, 2)), self.p.sum(axis=(0, 1))

    def mean(self) -> np.ndarray:
        """Mean pose; theta is the circular mean ``atan2(E[sin theta], E[cos theta])``."""
        px, py, pt = self.marginals()
        theta = np.arctan2(pt @ np.sin(self.grid.thetas), pt @ np.cos(self.grid.thetas))
        return np.array([px @ self.grid.xs, py @ self.grid.ys, theta])

    def variance(self) -> np.ndarray:
        """Per-dimension variance; theta's is ``E[wrap(theta - mean_theta)^2]`` about the circular mean."""
        px, py, pt = self.marginals()
        m = self.mean()
        dtheta = poses.wrap_angle(self.grid.thetas - m[2])
        return np.array([px @ (self.grid.xs - m[0]) ** 2, py @ (self.grid.ys - m[1]) ** 2, pt @ dtheta ** 2])

    def entropy(self) -> float:
        """``H(b) = -sum_w b(w) log b(w)`` in nats."""
        p = self.p[self.p > 0]
        return float(-(p * np.log(p)).sum())

    def mass_where(self, mask: np.ndarray) -> float:
        """``sum_{w in mask} b(w)``."""
        return float(self.p[mask].sum())

    def sample(self, rng: np.random.Generator, size: int | None = None) -> np.ndarray:
        """Poses drawn from the belief: a cell with probability ``b(w)``, then uniformly within the cell."""
        count = 1 if size is None else size
        flat = rng.choice(self.p.size, size=count, p=self.p.ravel())
        i, j, k = np.unravel_index(flat, self.p.shape)
        centres = np.stack([self.grid.xs[i], self.grid.ys[j], self.grid.thetas[k]], axis=-1)
        jitter = (rng.random((count, 3)) - 0.5) * self.grid.spacing
        samples = centres + jitter
        samples[:, 2] = poses.wrap_angle(samples[:, 2])
        return samples[0] if size is None else samples

    def summary(self) -> dict:
        mean, var = self.mean(), self.variance()
        return {"map_pose": self.map_pose().tolist(), "map_probability": float(self.p.max()),
                "mean": mean.tolist(), "std": np.sqrt(var).tolist(), "entropy": self.entropy(),
                "remainder_mass": self.remainder_mass}


def initial_belief(center, sigma, shape=DEFAULT_SHAPE, num_sigma: float = 3.0) -> Belief:
    """The paper's initial belief: a discretised Gaussian about ``center`` with standard deviations ``sigma``
    on a grid of ``num_sigma`` standard deviations each way."""
    return Belief.gaussian(PoseGrid.around(center, sigma, shape=shape, num_sigma=num_sigma), sigma, mean=center)

"""The transition model ``Pr(w' | w, a)`` (section IV-B).

Information and goal WRTs are not meant to move the object, but may bump it:

* no contact observed: the object did not move, ``Pr(w' | w) = [w' = w]``;
* contacts observed: a mixture of staying put and being bumped,

  ``Pr(w_j | w_i) ∝ (1 - p_b) G(d_p(w_i, w_j); 0, sigma_s^2) + p_b G(d_p(bump(w_i, phi, c), w_j); 0, sigma_b^2)``

  where ``d_p`` weighs 1 cm of position like 0.1 rad of rotation, and ``bump`` pushes the object by a unit
  force ``-n_i`` at each contact location ``l_i``: it translates a fixed distance per unit net force and rotates
  a fixed angle per unit net torque about the centre of mass.

Re-orientation WRTs use a three-mode mixture: the re-orientation fails (the object stays), succeeds exactly
(the object is turned by the WRT's rotation about its centre of mass), or ends half-way, each mode with a
wider spread.

Since ``d_p^2 = dx^2 + dy^2 + (k dtheta)^2`` with ``k = 0.1 m/rad``, the Gaussian factorises over the three
axes and each mixture component is a separable blur. Every source cell's mass is renormalised over the
grid, so the transition conserves probability exactly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np

from wrt_drake import poses
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.belief.observation_model import unique_contacts
from wrt_drake.task.observation import Contact, Observation

#: ``d_p`` weighs 1 cm of translation like 0.1 rad of rotation: metres per radian.
POSE_METRIC_M_PER_RAD = 0.01 / 0.1


@dataclass(frozen=True)
class BumpModel:
    """Parameters of the stay/bump mixture (SI units; sigmas are in ``d_p`` metres).

    ``sigma_stay`` is what one contact action moves an object that is not bumped: measured in the station's
    episodes (guarded moves at 0.1 m/s, fingers closing to contact), x and y move by about 1 mm and theta by
    0.01-0.017 rad (1-1.7 mm of ``d_p``), hence 2 mm; a wider blur (4 mm) threw away, at every contact, more
    than the goal regions of a few millimetres allow, and the risk could not fall below the threshold."""

    p_bump: float = 0.2
    sigma_stay: float = 0.002
    sigma_bump: float = 0.01
    metres_per_unit_force: float = 0.01
    radians_per_unit_torque: float = 1.0


@dataclass(frozen=True)
class ReorientationModel:
    """Three outcomes of a re-orientation WRT whose turn was carried out (the executor reports one that let go
    without turning, and that is an information WRT's outcome) turning the object by ``delta_theta`` about its
    COM: it failed (stayed), succeeded, or ended half-way.

    Measured on the WAM (tests/test_reorient_wam.py): at the true pose the pitcher and the drill turned by their
    angle within 2 deg, the centre of mass moving 12-17 mm; at wrong beliefs (10-50 deg, up to 4 cm off) 3 of 5
    turned fully and 2 fell short (by 6 and 30 deg); none stayed where it was. Success is therefore the likeliest
    outcome, and with the failure spread as wide as the success (both 2 cm of ``d_p``) the turned pose is also
    the belief's MAP pose; with ``p_fail = 0.2`` and ``sigma_fail = 0.01`` the MAP stayed on the unturned pose
    (its peak ``p / sigma^3`` four times the success's), and the next WRT was instantiated there."""

    delta_theta: float
    p_fail: float = 0.1
    p_success: float = 0.6
    p_between: float = 0.3
    sigma_fail: float = 0.02
    sigma_success: float = 0.02
    sigma_between: float = 0.03


def _gaussian_matrix(centres: np.ndarray, targets: np.ndarray, sigma: float, period: float | None) -> np.ndarray:
    """``M[s, t] ∝ exp(-(targets[t] - centres[s])^2 / 2 sigma^2)``, each row normalised to 1.

    Each row's exponents are taken relative to its nearest target, so a spread far below the grid spacing (a
    fitted 0.4 mm stay on 1 cm cells) puts the row's mass on its nearest targets instead of underflowing to 0/0."""
    d = targets[None, :] - centres[:, None]
    if period is not None:
        d = (d + period / 2) % period - period / 2
    z = 0.5 * (d / sigma) ** 2
    M = np.exp(-(z - z.min(axis=1, keepdims=True)))
    M /= M.sum(axis=1, keepdims=True)
    return M


@functools.lru_cache(maxsize=64)
def _blur_matrices(grid: PoseGrid, sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (_gaussian_matrix(grid.xs, grid.xs, sigma, None), _gaussian_matrix(grid.ys, grid.ys, sigma, None),
            _gaussian_matrix(grid.thetas, grid.thetas, sigma / POSE_METRIC_M_PER_RAD, 2 * np.pi))


def separable_blur(p: np.ndarray, grid: PoseGrid, sigma: float) -> np.ndarray:
    """Move each cell's mass to ``G(d_p(w, w'); 0, sigma^2)`` over the grid, per-source normalised."""
    Mx, My, Mt = _blur_matrices(grid, float(sigma))
    out = np.tensordot(Mx, p, axes=(0, 0))                       # (a, j, k)
    out = np.tensordot(My, out, axes=(0, 1)).transpose(1, 0, 2)   # (a, b, k)
    return np.tensordot(out, Mt, axes=(2, 0))                     # (a, b, c)


@numba.njit(cache=True)
def _splat_kernel(p, f, shape, wraps, out):
    nx, ny, nt = shape[0], shape[1], shape[2]
    for i in range(nx):
        for j in range(ny):
            for k in range(nt):
                mass = p[i, j, k]
                if mass == 0.0:
                    continue
                fx, fy, ft = f[i, j, k, 0], f[i, j, k, 1], f[i, j, k, 2]
                bx, by, bt = int(np.floor(fx)), int(np.floor(fy)), int(np.floor(ft))
                ax, ay, at = fx - bx, fy - by, ft - bt
                for cx in range(2):
                    wx = ax if cx == 1 else 1.0 - ax
                    ix = min(max(bx + cx, 0), nx - 1)
                    for cy in range(2):
                        wy = ay if cy == 1 else 1.0 - ay
                        iy = min(max(by + cy, 0), ny - 1)
                        for ct in range(2):
                            wt = at if ct == 1 else 1.0 - at
                            it = bt + ct
                            it = it % nt if wraps else min(max(it, 0), nt - 1)
                            out[ix, iy, it] += mass * wx * wy * wt


def _splat(p: np.ndarray, grid: PoseGrid, targets: np.ndarray) -> np.ndarray:
    """Push each cell's mass to the pose ``targets[i, j, k]`` by trilinear splatting (clamped to the grid)."""
    spacing = grid.spacing
    f = np.empty_like(targets)
    f[..., 0] = (targets[..., 0] - grid.xs[0]) / spacing[0]
    f[..., 1] = (targets[..., 1] - grid.ys[0]) / spacing[1]
    if grid.wraps:
        f[..., 2] = np.mod(targets[..., 2] - grid.thetas[0], 2 * np.pi) / spacing[2]
    else:
        f[..., 2] = (grid.theta_offset(targets[..., 2]) + grid.half_extent[2]) / spacing[2] - 0.5
    out = np.zeros(grid.shape)
    _splat_kernel(np.ascontiguousarray(p), f, np.asarray(grid.shape, dtype=np.int64), bool(grid.wraps), out)
    return out


def bump_targets(grid: PoseGrid, com_O: np.ndarray, contact_points_W: np.ndarray, contact_normals_W: np.ndarray,
                 model: BumpModel) -> np.ndarray:
    """``bump(w_bar, phi, c)`` for every cell: (nx, ny, nt, 3).

    Unit forces ``v_i = -n_i`` at ``l_i``; net force ``F = sum v_i`` (horizontal part) and torque about the
    centre of mass ``tau = sum ((l_i - c_W(w)) x v_i)_z``; the pose moves by ``metres_per_unit_force * F`` and
    turns by ``radians_per_unit_torque * tau``.
    """
    W = grid.poses()
    v = -np.asarray(contact_normals_W, dtype=float)
    l = np.asarray(contact_points_W, dtype=float)
    F = v[:, :2].sum(axis=0)
    c, s = np.cos(W[..., 2]), np.sin(W[..., 2])
    com_x = W[..., 0] + c * com_O[0] - s * com_O[1]
    com_y = W[..., 1] + s * com_O[0] + c * com_O[1]
    rx = l[:, 0][None, None, None, :] - com_x[..., None]
    ry = l[:, 1][None, None, None, :] - com_y[..., None]
    tau = (rx * v[:, 1] - ry * v[:, 0]).sum(axis=-1)
    targets = W.copy()
    targets[..., 0] += model.metres_per_unit_force * F[0]
    targets[..., 1] += model.metres_per_unit_force * F[1]
    targets[..., 2] = poses.wrap_angle(W[..., 2] + model.radians_per_unit_torque * tau)
    return targets


def rotate_about_com(grid: PoseGrid, com_O: np.ndarray, delta_theta: float) -> np.ndarray:
    """The pose of every cell after turning the object by ``delta_theta`` about its centre of mass."""
    W = grid.poses()
    c, s = np.cos(W[..., 2]), np.sin(W[..., 2])
    com_x = W[..., 0] + c * com_O[0] - s * com_O[1]
    com_y = W[..., 1] + s * com_O[0] + c * com_O[1]
    cd, sd = np.cos(delta_theta), np.sin(delta_theta)
    out = np.empty_like(W)
    out[..., 0] = com_x + cd * (W[..., 0] - com_x) - sd * (W[..., 1] - com_y)
    out[..., 1] = com_y + sd * (W[..., 0] - com_x) + cd * (W[..., 1] - com_y)
    out[..., 2] = poses.wrap_angle(W[..., 2] + delta_theta)
    return out


@numba.njit(cache=True, parallel=True)
def _theta_mix(p, centres, thetas, inv_sigma):
    """``q[i, j, c] = sum_k p[i, j, k] G(wrap(theta_c - centres[i, j, k])) / Z_ijk`` (one 1-D Gaussian per cell,
    its exponents relative to the nearest centre so that ``Z_ijk`` never underflows)."""
    nx, ny, nt = p.shape
    nc = thetas.shape[0]
    q = np.zeros((nx, ny, nc))
    for i in numba.prange(nx):
        w = np.empty(nc)
        for j in range(ny):
            for k in range(nt):
                mass = p[i, j, k]
                if mass == 0.0:
                    continue
                nearest = np.inf
                for c in range(nc):
                    d = thetas[c] - centres[i, j, k]
                    d = (d + np.pi) % (2 * np.pi) - np.pi  # poses.wrap_angle, written out for numba
                    w[c] = 0.5 * (d * inv_sigma) ** 2
                    nearest = min(nearest, w[c])
                total = 0.0
                for c in range(nc):  # relative to the nearest centre: no 0/0 for a spread below the spacing
                    w[c] = np.exp(-(w[c] - nearest))
                    total += w[c]
                for c in range(nc):
                    q[i, j, c] += mass * w[c] / total
    return q


def bump_blur(p: np.ndarray, grid: PoseGrid, targets: np.ndarray, sigma: float) -> np.ndarray:
    """``sum_i p_i G(d_p(bump(w_i), w_j); 0, sigma^2) / Z_i``, exactly.

    The net force, hence the translation, is the same for every source cell, so the x and y factors are
    31 x 31 matrices; the rotation depends on the source through the torque about its centre of mass, so the
    theta factor is one normalised 1-D Gaussian per source cell. Per-source normalisation over the grid
    factorises the same way because the grid is a product of its axes.
    """
    shift = targets[0, 0, 0, :2] - grid.pose((0, 0, 0))[:2]
    Mx = _gaussian_matrix(grid.xs + shift[0], grid.xs, sigma, None)
    My = _gaussian_matrix(grid.ys + shift[1], grid.ys, sigma, None)
    q = _theta_mix(np.ascontiguousarray(p), np.ascontiguousarray(targets[..., 2]), grid.thetas,
                   POSE_METRIC_M_PER_RAD / sigma)
    out = np.tensordot(Mx, q, axes=(0, 0))
    out = np.tensordot(My, out, axes=(0, 1)).transpose(1, 0, 2)
    return out


def transition_contacts(observation: Observation) -> tuple[Contact, ...]:
    """The contacts that push the object in the bump model: every physical contact once.

    A finger that was already touching when the arm stopped is reported by the arm aspect (any sensor on the
    hand) and again by its own finger aspect, the same reading twice; :attr:`Observation.contacts` lists it
    twice, and a bump built from that list doubles that contact's unit force (a 1 cm bump became 2 cm). These
    are the contacts the likelihood counts (:func:`~wrt_drake.belief.observation_model.unique_contacts`:
    one per sensor and location, in the aspect that first read it)."""
    return tuple(contact for _, contact in unique_contacts(observation))


def predict_contact(belief: Belief, com_O: np.ndarray, contact_points_W: np.ndarray,
                    contact_normals_W: np.ndarray, model: BumpModel = BumpModel()) -> Belief:
    """``sum_w Pr(w' | w, a) b(w)`` for an information or goal WRT (see the module docstring)."""
    if len(contact_points_W) == 0:
        return belief.copy()
    grid = belief.grid
    stay = separable_blur(belief.p, grid, model.sigma_stay)
    targets = bump_targets(grid, com_O, contact_points_W, contact_normals_W, model)
    bumped = bump_blur(belief.p, grid, targets, model.sigma_bump)
    return Belief(grid, (1.0 - model.p_bump) * stay + model.p_bump * bumped)


def predict_reorientation(belief: Belief, com_O: np.ndarray, model: ReorientationModel) -> Belief:
    """The three-mode transition of a re-orientation WRT."""
    grid = belief.grid
    fail = separable_blur(belief.p, grid, model.sigma_fail)
    done = separable_blur(_splat(belief.p, grid, rotate_about_com(grid, com_O, model.delta_theta)), grid,
                          model.sigma_success)
    half = separable_blur(_splat(belief.p, grid, rotate_about_com(grid, com_O, model.delta_theta / 2)), grid,
                          model.sigma_between)
    total = model.p_fail + model.p_success + model.p_between
    mixed = (model.p_fail * fail + model.p_success * done + model.p_between * half) / total
    return Belief(grid, mixed)

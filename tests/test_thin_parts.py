"""Thin features (issue 16, item 5): the cores of thin parts and the count of swept samples in them
(the belief they move: ``tests/test_thin_handle_belief.py``)."""

import numpy as np
import pytest

from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.geometry.thin_parts import ThinCores, thin_core_samples, thin_core_samples_reference, thin_cores
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object

pytestmark = pytest.mark.xdist_group("geometry")

_GEOMETRY = {}


def geometry_and_grid(name):
    if name not in _GEOMETRY:
        geometry = object_geometry(load_object(name))
        _GEOMETRY[name] = (geometry, signed_distance_grid(geometry))
    return _GEOMETRY[name]


def core_points_O(cores: ThinCores) -> np.ndarray:
    return cores.origin + cores.spacing * np.argwhere(cores.mask)


@pytest.mark.slow
def test_tea_cup_core_is_its_handle_and_thick_objects_have_none():
    geometry, sdf = geometry_and_grid("giant_tea_cup")
    cores = thin_cores(sdf)
    p = core_points_O(cores)
    assert len(p) > 100
    # the handle: eight 5 mm capsules; every core node is deeper than d_core = 2 mm in one of them
    axis_distance = []
    for piece in (q for q in geometry.spec.pieces if q.name.startswith("handle")):
        X = geometry.X_O_authored @ piece.pose.matrix()
        a = X[:3, :3] @ [0, 0, -piece.length_m / 2] + X[:3, 3]
        b = X[:3, :3] @ [0, 0, piece.length_m / 2] + X[:3, 3]
        t = np.clip((p - a) @ (b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        axis_distance.append(np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1))
    assert np.all(np.min(axis_distance, axis=0) < 0.005 - 0.002 + 1e-6)
    assert np.all(np.hypot(p[:, 0], p[:, 1]) > 0.065)         # none in the body
    # the can (r = 33 mm) and the box (60 mm thinnest side) have no core: the opening leaves uncovered only
    # slivers under 1.76 mm deep at 90 deg edges, and at the corners (up to 2.54 mm) no node deeper than d_core
    assert thin_cores(geometry_and_grid("can")[1]).empty
    assert thin_cores(geometry_and_grid("box")[1]).empty


def test_core_of_a_synthetic_slab_and_block():
    """A 6 mm slab on a 40 mm block: the slab's middle is core, the block is not (exact distances)."""
    from wrt_drake.geometry.sdf import SignedDistanceGrid

    h = 0.001
    axes = [np.arange(-0.03, 0.0301, h), np.arange(-0.03, 0.0301, h), np.arange(-0.03, 0.0601, h)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")

    def box_sd(cx, cy, cz, hx, hy, hz):
        q = np.stack([np.abs(X - cx) - hx, np.abs(Y - cy) - hy, np.abs(Z - cz) - hz])
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=0)
        return outside + np.minimum(q.max(axis=0), 0.0)

    block = box_sd(0, 0, 0, 0.02, 0.02, 0.02)
    slab = box_sd(0, 0, 0.035, 0.02, 0.003, 0.015)        # 6 mm thick in y, on top of the block
    values = np.minimum(block, slab).astype(np.float32)
    sdf = SignedDistanceGrid(origin=np.array([a[0] for a in axes]), spacing=h, values=values,
                             object_bounds=np.array([[-0.02, -0.02, -0.02], [0.02, 0.02, 0.05]]))
    cores = thin_cores(sdf, thin_radius_m=0.006, core_depth_m=0.002)
    assert cores.contains([[0.0, 0.0, 0.040]])[0]                    # the slab's mid-plane
    assert not cores.contains([[0.0, 0.0025, 0.040]])[0]             # 0.5 mm under its face: not core
    assert not cores.contains([[0.0, 0.0, 0.0], [0.01, 0.01, 0.01], [0.0, 0.0, -0.017]]).any()  # the block


@pytest.mark.slow
def test_count_matches_reference_with_active_mask_and_cap():
    _, sdf = geometry_and_grid("giant_tea_cup")
    cores = thin_cores(sdf)
    rng = np.random.default_rng(4)
    centre = core_points_O(cores).mean(axis=0)
    points = centre + rng.uniform(-0.04, 0.04, (3000, 3))
    xs, ys, thetas = np.linspace(-0.01, 0.01, 5), np.linspace(-0.01, 0.01, 4), np.deg2rad(np.linspace(-20, 20, 9))
    reference = thin_core_samples_reference(points, xs, ys, thetas, cores)
    assert reference.max() >= 20 and reference.min() >= 0
    np.testing.assert_array_equal(thin_core_samples(points, xs, ys, thetas, cores), reference)
    active = rng.random(reference.shape) < 0.5
    np.testing.assert_array_equal(thin_core_samples(points, xs, ys, thetas, cores, active=active),
                                  np.where(active, reference, 0))
    np.testing.assert_array_equal(thin_core_samples(points, xs, ys, thetas, cores, cap=7), np.minimum(reference, 7))


def test_a_mask_in_one_corner_culls_points_without_changing_a_count():
    """Points that reach the cores only at inactive poses are culled (to the active cells' rectangle); the
    counts at the active cells are the unmasked ones."""
    _, sdf = geometry_and_grid("giant_tea_cup")
    cores = thin_cores(sdf)
    rng = np.random.default_rng(9)
    centre = core_points_O(cores).mean(axis=0)
    xs, ys, thetas = np.linspace(-0.08, 0.08, 9), np.linspace(-0.08, 0.08, 9), np.deg2rad(np.linspace(-20, 20, 5))
    # core points carried to every pose of the grid, so that every region of it has counts
    points = np.concatenate([centre + [x, y, 0.0] + rng.uniform(-0.01, 0.01, (60, 3)) for x in xs for y in ys])
    full = thin_core_samples(points, xs, ys, thetas, cores)
    corner = np.zeros(full.shape, dtype=bool)
    corner[7:, :2, :] = True
    assert full[corner].sum() > 20 and full[~corner].sum() > 20
    np.testing.assert_array_equal(thin_core_samples(points, xs, ys, thetas, cores, active=corner),
                                  np.where(corner, full, 0))

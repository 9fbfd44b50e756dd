"""Geometry layer: signed-distance grids, hand surface points and swept paths, the penetration kernel."""

import time

import numpy as np

from wrt_drake import poses
import pytest
import trimesh
from scipy.spatial import cKDTree

from wrt_drake.geometry import hand_points as hp
from wrt_drake.geometry import sdf as sdf_mod
from wrt_drake.geometry import penetration as pen
from wrt_drake.geometry.penetration import max_penetration, max_penetration_reference, nearest_face
from wrt_drake.geometry.sdf import exact_signed_distance, signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.robot import barrett as B
from wrt_drake.robot.hand_layout import JOINT_NAMES

pytestmark = pytest.mark.xdist_group("geometry")


@pytest.fixture(scope="module")
def cache():
    """The run's cache folder (conftest's, or ``$WRT_DRAKE_CACHE``): the grids these tests check are the
    ones every other test and the estimator use, built once per run on a fresh machine (a giant tea cup
    grid takes about 25 s); :func:`test_grid_is_cached` builds into a folder of its own."""
    from wrt_drake.cache import cache_dir

    return cache_dir()


_GRIDS = {}


def grid(name, cache):
    key = (name, str(cache))
    if key not in _GRIDS:
        geom = object_geometry(load_object(name))
        _GRIDS[key] = (geom, signed_distance_grid(geom))
    return _GRIDS[key]


def near_surface_points(mesh, n, band, seed=0):
    rng = np.random.default_rng(seed)
    pts, faces = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return pts + mesh.face_normals[faces] * rng.uniform(-band, band, (n, 1))


# ----------------------------------------------------------------------------------------------
# Signed-distance grid.


@pytest.mark.slow
@pytest.mark.parametrize("name", ["can", "box", "giant_tea_cup", "power_drill"])
def test_grid_matches_exact_distance_near_surface(name, cache):
    geom, g = grid(name, cache)
    pts = near_surface_points(geom.mesh, 5000, 0.01)
    exact = exact_signed_distance(geom.mesh, pts)
    err = np.abs(g.distance(pts) - exact)
    # trilinear error: ~h^2 kappa on smooth parts, up to ~h/3 on creases of phi (edges, medial axes)
    assert np.quantile(err, 0.99) < 5e-4 and err.max() < 0.375 * g.spacing, \
        f"{name}: errors q99 {np.quantile(err, 0.99) * 1e3:.3f} mm, max {err.max() * 1e3:.3f} mm"
    # sign convention: negative inside (trimesh's is the opposite)
    inside = trimesh.proximity.signed_distance(geom.mesh, pts[:200]) > 2e-3
    assert np.all(g.distance(pts[:200][inside]) < 0)


@pytest.mark.slow
def test_normals_box_face_and_cylinder_side(cache):
    geom, g = grid("box", cache)
    lo, hi = geom.bounds
    rng = np.random.default_rng(1)
    n = 500
    p = np.column_stack([hi[0] + rng.uniform(-0.008, 0.008, n),
                         rng.uniform(lo[1] + 0.012, hi[1] - 0.012, n),
                         rng.uniform(lo[2] + 0.012, hi[2] - 0.012, n)])
    d, normal = g.distance_and_normal(p)
    assert np.allclose(d, p[:, 0] - hi[0], atol=1e-5)
    assert np.abs(normal - [1.0, 0.0, 0.0]).max() < 1e-3

    geom, g = grid("can", cache)
    r = 0.033
    phi = rng.uniform(0, 2 * np.pi, n)
    rho = r + rng.uniform(-0.006, 0.006, n)
    p = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), rng.uniform(0.03, 0.09, n)])
    d, normal = g.distance_and_normal(p)
    assert np.abs(d - (rho - r)).max() < 5e-4
    radial = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(n)])
    assert np.degrees(np.arccos(np.clip(np.sum(normal * radial, axis=1), -1, 1))).max() < 3.0


@pytest.mark.slow
def test_normals_unit_everywhere_and_extension_beyond_grid(cache):
    geom, g = grid("giant_tea_cup", cache)
    rng = np.random.default_rng(2)
    lo, hi = g.origin - 0.05, g.upper + 0.05  # the whole grid box and beyond it
    p = rng.uniform(lo, hi, (20000, 3))
    p = np.vstack([p, g.origin + g.spacing * np.argwhere(g.values < -0.004)[::50]])  # lattice nodes deep inside
    d, normal = g.distance_and_normal(p)
    assert np.all(np.isfinite(normal)) and np.allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-9)
    assert np.allclose(d, g.distance(p), atol=1e-9)
    # beyond the grid: positive, increasing along an outward ray, normals pointing away from the object
    ray = g.upper + np.linspace(0.0, 0.5, 50)[:, None] * np.array([1.0, 0.3, 0.2])
    d_ray, n_ray = g.distance_and_normal(ray)
    assert np.all(d_ray > 0) and np.all(np.diff(d_ray) > 0)
    assert np.all(n_ray @ np.array([1.0, 0.3, 0.2]) > 0)


@pytest.mark.slow
def test_thin_handle_depth(cache):
    geom, g = grid("giant_tea_cup", cache)
    handles = [p for p in geom.spec.pieces if p.name.startswith("handle")]
    rng = np.random.default_rng(3)
    pts = []
    for piece in handles:
        X = piece.pose.matrix()
        for _ in range(60):
            a = rng.uniform(-0.5, 0.5) * piece.length_m
            u = rng.normal(size=2)
            u *= rng.uniform(0.0, 0.0045) / np.linalg.norm(u)
            pts.append(X[:3, :3] @ [u[0], u[1], a] + X[:3, 3])
    pts = np.array(pts) @ geom.X_O_authored[:3, :3].T + geom.X_O_authored[:3, 3]
    exact = exact_signed_distance(geom.mesh, pts)
    d = g.distance(pts)
    assert np.all(exact < 0) and np.all(d < 0)
    err = np.abs(d - exact)
    # trilinear interpolation flattens the ridge of phi on a capsule's axis: at most h / sqrt 2 there
    # (1.4 mm at h = 2 mm); off the axis the error is far smaller
    assert err.max() < g.spacing / np.sqrt(2)
    assert np.quantile(err, 0.9) < 1e-3


@pytest.mark.slow
def test_sweep_through_handle_is_caught_only_when_dense(cache):
    geom, g = grid("giant_tea_cup", cache)
    handle = next(p for p in geom.spec.pieces if p.name == "handle_0")
    centre = geom.X_O_authored[:3, :3] @ handle.pose.xyz_m + geom.X_O_authored[:3, 3]
    path = np.stack([np.eye(4), np.eye(4)])
    path[0, :3, 3] = centre + [0, -0.05, 0]
    path[1, :3, 3] = centre + [0, 0.05, 0]
    zero = (np.zeros(1), np.zeros(1), np.zeros(1))
    dense = hp.sweep_rigid_points(np.zeros((1, 3)), path, max_step=0.003)
    assert 0.1 / 0.003 / 2 <= len(dense) <= 0.1 / 0.003 + 2  # one point per 3 mm voxel along the line
    depth = max_penetration(dense, *zero, g)[0, 0, 0]
    assert depth > 0.003
    coarse = centre + np.column_stack([np.zeros(6), np.linspace(-0.05, 0.05, 6), np.zeros(6)])  # every 2 cm
    assert max_penetration(coarse, *zero, g)[0, 0, 0] == 0.0


@pytest.mark.slow
def test_grid_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("WRT_DRAKE_CACHE", str(tmp_path))      # an empty cache of its own
    geom = object_geometry(load_object("tea_box"))
    path = sdf_mod.sdf_cache_file(geom.mesh, 0.004, 0.02)
    assert not path.exists()
    start = time.perf_counter()
    first = signed_distance_grid(geom, spacing=0.004, margin=0.02)
    build = time.perf_counter() - start
    assert path.is_file()

    def fail(*args, **kwargs):
        raise AssertionError("rebuilt instead of reading the cache")

    monkeypatch.setattr(sdf_mod, "build_signed_distance_grid", fail)
    start = time.perf_counter()
    second = signed_distance_grid(geom, spacing=0.004, margin=0.02)
    load = time.perf_counter() - start
    assert np.array_equal(first.values, second.values) and np.allclose(first.origin, second.origin)
    assert load < build
    with pytest.raises(AssertionError):  # another spacing is another entry
        signed_distance_grid(geom, spacing=0.005, margin=0.02)


@pytest.mark.slow
def test_adaptive_spacing_respects_thin_features(cache):
    cup = object_geometry(load_object("giant_tea_cup"))
    cooler = object_geometry(load_object("cooler"))
    assert sdf_mod.thinnest_feature_m(cup) == pytest.approx(0.010)
    assert sdf_mod.default_spacing(cup) <= 0.010 / 3
    ext = cooler.bounds[1] - cooler.bounds[0] + 2 * sdf_mod.DEFAULT_MARGIN_M
    h = sdf_mod.default_spacing(cooler)
    assert h > sdf_mod.DEFAULT_SPACING_M
    assert np.prod(np.ceil(ext / h) + 1) <= sdf_mod.MAX_ADAPTIVE_NODES * 1.05


# ----------------------------------------------------------------------------------------------
# Penetration kernel.


def random_case(rng, geom, n_points):
    lo, hi = geom.bounds
    pts = rng.uniform(lo - 0.04, hi + 0.04, (n_points, 3))
    xs = np.sort(rng.uniform(-0.12, 0.12, 7))
    ys = np.sort(rng.uniform(-0.12, 0.12, 6))
    thetas = rng.uniform(-np.pi, np.pi, 5)
    return pts, xs, ys, thetas


@pytest.mark.slow
@pytest.mark.parametrize("name", ["giant_tea_cup", "box", "can"])
def test_max_penetration_matches_reference(name, cache):
    geom, g = grid(name, cache)
    rng = np.random.default_rng(4)
    for trial in range(3):
        pts, xs, ys, thetas = random_case(rng, geom, 15)
        ref = max_penetration_reference(pts, xs, ys, thetas, g)
        assert 0.05 < np.mean(ref > 0) < 0.95  # a mix of free and colliding poses
        fast = max_penetration(pts, xs, ys, thetas, g)
        assert np.abs(fast - ref).max() < 1e-9
        active = rng.random(ref.shape) < 0.6
        masked = max_penetration(pts, xs, ys, thetas, g, active=active)
        assert np.abs(masked - np.where(active, ref, 0.0)).max() < 1e-9
        assert np.abs(max_penetration_reference(pts, xs, ys, thetas, g, active) - masked).max() < 1e-9


@pytest.mark.slow
def test_culling_and_tree_never_change_the_result(cache):
    geom, g = grid("giant_tea_cup", cache)
    rng = np.random.default_rng(5)
    # a realistic cloud: the hand swept through the cup, plus points far away that culling removes
    X0 = poses.transform(poses.rotation_y(np.pi / 2), (-0.25, 0.0, 0.06))
    X1 = X0.copy()
    X1[0, 3] = 0.05
    pts = hp.swept_points(np.stack([X0, X1]), np.zeros((2, 8)), max_step=0.004)
    far = rng.uniform(-1.0, 1.0, (500, 3)) + [0, 0, 2.0]
    xs, ys, thetas = np.linspace(-0.05, 0.05, 5), np.linspace(-0.04, 0.04, 4), np.linspace(-1.2, 1.2, 4)
    ref = max_penetration_reference(np.vstack([pts, far]), xs, ys, thetas, g)
    assert ref.max() > 0.02 and ref.min() >= 0.0
    for leaf in (0.002, 0.006, 0.03):
        fast = max_penetration(np.vstack([far, pts]), xs, ys, thetas, g, leaf=leaf)
        assert np.abs(fast - ref).max() < 1e-9
    assert np.all(max_penetration(far, xs, ys, thetas, g) == 0.0)
    cap = float(np.median(ref))
    capped = max_penetration(pts, xs, ys, thetas, g, cap=cap)
    below = ref < cap
    assert below.any() and not below.all()
    assert np.abs(capped[below] - ref[below]).max() < 1e-9
    assert np.all(capped[~below] >= cap) and np.all(capped[~below] <= ref[~below] + 1e-12)


def hand_sweeps(geom):
    """Realistic swept paths: the goal grasp's approach (0.2 m above the stand-off, down, then in) with the
    hand open, and the fingers closing at the goal pose, sampled as the observation model does (4 mm)."""
    goal = geom.spec.goal_grasp
    X_stand = goal.X_OH_start()
    X_above = X_stand.copy()
    X_above[2, 3] += 0.2
    approach = hp.swept_points(np.stack([X_above, X_stand, goal.X_OH()]), np.zeros((3, 8)), max_step=0.004)
    closed = np.zeros(8)
    closed[[2, 4, 6]] = 2.0
    closed[[3, 5, 7]] = 2.0 / 3.0
    closing = hp.swept_points(np.stack([goal.X_OH()] * 2), np.stack([np.zeros(8), closed]), max_step=0.004)
    return {"approach": approach, "closing": closing}


def episode_grids(rng, shapes=((21, 21, 13), (15, 15, 9))):
    """The paper's high-uncertainty pose grid (+-3 sigma, coarser) and a narrow one, each with an active mask
    like the estimator's (a blob of cells about a random centre)."""
    cases = []
    for half, shape in zip(((0.15, 0.15, np.pi / 2), (0.03, 0.03, np.radians(9.0))), shapes):
        xs, ys, thetas = (np.linspace(-e, e, n) for e, n in zip(half, shape))
        X, Y, T = np.meshgrid(xs, ys, thetas, indexing="ij")
        c = rng.uniform(-0.5, 0.5, 3) * half
        blob = ((X - c[0]) / half[0]) ** 2 + ((Y - c[1]) / half[1]) ** 2 + ((T - c[2]) / half[2]) ** 2 < 0.6
        cases.append((xs, ys, thetas, blob))
    return cases


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "can", "giant_tea_cup", "power_drill"])
def test_kernel_equals_the_reference_on_real_sweeps_with_masks_and_cap(name, cache):
    """On the hand's real sweeps (every 10th point, to keep the numpy reference affordable) over episode-like
    grids and masks, the depths equal the reference's; with ``cap`` they do below it and are >= cap above."""
    geom, g = grid(name, cache)
    rng = np.random.default_rng(7)
    cap = 0.02  # the observation model's d_max = 4 sigma_p
    seen = np.zeros(3, dtype=int)  # free cells, exact depths below cap, cells at or beyond cap
    for kind, pts in hand_sweeps(geom).items():
        pts = pts[::10]
        for xs, ys, thetas, blob in episode_grids(rng, shapes=((5, 5, 4), (4, 4, 3))):
            ref = max_penetration_reference(pts, xs, ys, thetas, g)
            seen += [np.sum(ref == 0), np.sum((ref > 0) & (ref < cap)), np.sum(ref >= cap)]
            for active in (None, blob):
                expected = ref if active is None else np.where(active, ref, 0.0)
                assert np.abs(max_penetration(pts, xs, ys, thetas, g, active=active) - expected).max() < 1e-12
                capped = max_penetration(pts, xs, ys, thetas, g, active=active, cap=cap)
                below = expected < cap
                assert np.abs(capped[below] - expected[below]).max(initial=0.0) < 1e-12
                assert np.all(capped[~below] >= cap)
    assert np.all(seen > 5), seen


@pytest.mark.slow
def test_kernel_equals_the_numpy_reference_on_a_real_sweep(cache):
    geom, g = grid("power_drill", cache)
    pts = hand_sweeps(geom)["closing"]
    xs, ys, thetas = np.linspace(-0.03, 0.03, 5), np.linspace(-0.03, 0.03, 4), np.radians([-9.0, 0.0, 4.0])
    ref = max_penetration_reference(pts, xs, ys, thetas, g)
    assert 0.1 < np.mean(ref > 0)
    for leaf in (0.003, pen.DEFAULT_LEAF_M, 0.03):
        assert np.abs(max_penetration(pts, xs, ys, thetas, g, leaf=leaf) - ref).max() < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "giant_tea_cup", "power_drill"])
def test_node_bound_is_a_lower_bound(name, cache):
    """_lattice_lower_bound(q, r) <= phi_O(p) for points p of the ball (q, r): near the surface, deep inside,
    and beyond the lattice (q clamped into it as the kernel does); and the 1-Lipschitz node values it rests
    on, over node pairs up to 37 lattice steps apart per axis."""
    geom, g = grid(name, cache)
    rng = np.random.default_rng(11)
    o, h, v = g.origin, g.spacing, g.values.astype(np.float64)
    lo, hi = o, g.upper
    n = 20000
    centres = np.vstack([near_surface_points(geom.mesh, n // 2, 0.01, seed=3),
                         rng.uniform(lo - 0.02, hi + 0.02, (n // 2, 3))])
    radius = rng.choice([0.0, 0.5 * h, h, 3 * h, 0.02, 0.06], n)
    u = rng.normal(size=(n, 3))
    u *= (radius * rng.uniform(0.0, 1.0, n) ** (1 / 3) / np.linalg.norm(u, axis=1))[:, None]
    points = centres + u
    q = np.clip(centres, lo, hi)
    bound = np.array([pen._lattice_lower_bound(g.values, *o, h, 1.0 / h, *qi, ri) for qi, ri in zip(q, radius)])
    assert np.all(bound <= g.distance(points))
    large = radius >= 3 * h  # tighter there than the trilinear slope bound phi(q) - sqrt(3) r (float32 slack)
    assert np.all(bound[large] > (g.distance(q) - np.sqrt(3.0) * (1.0 + 1e-4) * radius)[large])
    a = np.column_stack([rng.integers(0, m, 200000) for m in v.shape])
    b = np.clip(a + rng.integers(-37, 38, a.shape), 0, np.array(v.shape) - 1)
    gap = np.abs(v[tuple(a.T)] - v[tuple(b.T)])
    assert np.all(gap <= pen.NODE_SLACK * h * np.linalg.norm(a - b, axis=1) + 1e-12)


@pytest.mark.slow
def test_nearest_face(cache):
    geom, g = grid("box", cache)
    hi = geom.bounds[1]
    xs, ys, thetas = np.array([-0.01, 0.0, 0.02]), np.array([0.0, 0.01]), np.radians([0.0, 10.0, -75.0])
    contacts = np.array([[hi[0] + 0.003, 0.0, 0.04], [0.0, 0.0, hi[2] - 0.002]])
    dist, normal = nearest_face(contacts, xs, ys, thetas, g)
    assert dist.shape == (3, 2, 3, 2) and normal.shape == (3, 2, 3, 2, 3)
    # at the pose (0, 0, 0): 3 mm outside the +x face, 2 mm below the top face
    assert dist[1, 0, 0] == pytest.approx([0.003, 0.002], abs=1e-5)
    assert np.allclose(normal[1, 0, 0], [[1, 0, 0], [0, 0, 1]], atol=1e-3)
    # every pose: the same as transforming the contacts into O by hand and rotating n_O back into W
    for i, j, k in np.ndindex(3, 2, 3):
        c, s = np.cos(thetas[k]), np.sin(thetas[k])
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        d, n_O = g.distance_and_normal((contacts - [xs[i], ys[j], 0]) @ R)
        assert np.allclose(dist[i, j, k], np.abs(d), atol=1e-12)
        assert np.allclose(normal[i, j, k], n_O @ R.T, atol=1e-12)
    # the top-face normal stays +z; the side-face normal turns with the object
    assert np.allclose(normal[:, :, :, 1], [0, 0, 1], atol=1e-3)
    side = normal[1, 0, 1, 0]
    assert np.degrees(np.arctan2(side[1], side[0])) == pytest.approx(10.0, abs=0.5)


# ----------------------------------------------------------------------------------------------
# Hand points and swept paths.


def surface_distance(prim, p_B):
    """Analytic unsigned distance from points in the body frame to the primitive's surface."""
    p = (p_B - prim.X_BG[:3, 3]) @ prim.X_BG[:3, :3]
    if prim.shape == "box":
        half = np.asarray(prim.size) / 2
        q = np.abs(p) - half
        outside = np.linalg.norm(np.maximum(q, 0), axis=1)
        return np.where(np.all(q <= 0, axis=1), -np.max(q, axis=1), outside)
    r, L = prim.size
    rho = np.hypot(p[:, 0], p[:, 1])
    if prim.shape == "cylinder":
        a, b = rho - r, np.abs(p[:, 2]) - L / 2
        return np.where((a <= 0) & (b <= 0), -np.maximum(a, b),
                        np.hypot(np.maximum(a, 0), np.maximum(b, 0)))
    zc = np.clip(p[:, 2], -L / 2, L / 2)
    return np.abs(np.hypot(rho, p[:, 2] - zc) - r)


def q_dict(q):
    return dict(zip(JOINT_NAMES, q))


def test_hand_points_on_primitive_surfaces():
    pts = hp.hand_surface_points()
    assert set(pts) == set(hp.HAND_LINKS)
    for body, p_B in pts.items():
        prims = [p for p in B.HAND_PRIMITIVES if p.body == body]
        d = np.min([surface_distance(prim, p_B) for prim in prims], axis=0)
        assert d.max() < 1e-6, body
        # about 4.5 mm apart: every point has a neighbour within 6.5 mm, and no duplicates
        nn = cKDTree(p_B).query(p_B, k=2)[0][:, 1]
        assert nn.max() < 0.0065 and nn.min() > 1e-6, body
    assert 4000 < sum(len(p) for p in pts.values()) < 12000


def test_forward_kinematics_matches_barrett():
    rng = np.random.default_rng(6)
    for _ in range(5):
        q = rng.uniform(0, [np.pi, np.pi, 2.4, 0.8, 2.4, 0.8, 2.4, 0.8])
        poses = hp.hand_link_poses(q)
        for i in B.FINGERS:
            ref = B.hand_finger_poses(q_dict(q), i)
            assert np.allclose(poses[B.inner_body(i)][0], ref["I"], atol=1e-12)
            assert np.allclose(poses[B.tip_body(i)][0], ref["T"], atol=1e-12)


def test_hand_points_world_on_placed_primitives():
    X_WH = poses.transform(poses.rotation_z(0.3) @ poses.rotation_y(-1.2), (0.1, -0.2, 0.3))
    q = np.array([0.4, 0.4, 1.0, 0.33, 0.5, 0.17, 1.5, 0.5])
    for links in (None, hp.finger_links(2)):
        p_W = hp.hand_points_W(X_WH, q, links)
        names = hp.HAND_LINKS if links is None else links
        counts = [len(hp.hand_surface_points()[n]) for n in names]
        assert len(p_W) == sum(counts)
        offset = 0
        for name, n in zip(names, counts):
            if name == B.HAND_PALM_BODY:
                X_HB = np.eye(4)
            elif name.endswith("knuckle_link"):
                i = int(name[1])
                X_HB = B.X_HN[i] @ poses.transform(poses.rotation_z(B.SPREAD_SIGN[i] * q[JOINT_NAMES.index(f"f{i}_spread")]))
            else:
                ref = B.hand_finger_poses(q_dict(q), int(name[1]))
                X_HB = ref["I"] if "inner" in name else ref["T"]
            X_BW = np.linalg.inv(X_WH @ X_HB)
            p_B = p_W[offset:offset + n] @ X_BW[:3, :3].T + X_BW[:3, 3]
            prims = [p for p in B.HAND_PRIMITIVES if p.body == name]
            assert np.min([surface_distance(pr, p_B) for pr in prims], axis=0).max() < 1e-6, name
            offset += n


@pytest.mark.slow
def test_swept_points_spacing_and_dedup():
    X0 = poses.transform(poses.rotation_y(np.pi / 2), (-0.3, 0.0, 0.1))
    X1 = poses.transform(poses.rotation_z(0.8) @ poses.rotation_y(np.pi / 2), (-0.1, 0.05, 0.1))
    q0 = np.zeros(8)
    q1 = np.array([0.5, 0.5, 1.2, 0.4, 1.2, 0.4, 1.2, 0.4])
    step = 0.004
    links = hp.finger_links(3)
    swept = hp.swept_points(np.stack([X0, X1]), np.stack([q0, q1]), links, max_step=step)
    keys = np.floor(swept / step).astype(np.int64)
    assert len(np.unique(keys, axis=0)) == len(swept)  # one point per voxel
    # every point of the continuous sweep is near a returned point: half a step along the path plus a
    # voxel diagonal (rotations make the chord slightly shorter than the arc: 10 % slack)
    at = hp._interpolator(np.stack([X0, X1]), np.stack([q0, q1]))
    fine = hp._points_path(*at(np.linspace(0, 1, 3001)), links, hp.DEFAULT_SPACING_M).reshape(-1, 3)
    bound = 1.1 * (step / 2 + np.sqrt(3) * step)
    assert cKDTree(swept).query(fine)[0].max() < bound
    raw = len(hp.hand_points_W(X0, q0, links))
    assert len(swept) > 3 * raw  # densified, not just the two end poses
    # the two end poses alone leave most of the sweep far from any point
    ends = np.vstack([hp.hand_points_W(X0, q0, links), hp.hand_points_W(X1, q1, links)])
    assert cKDTree(ends).query(fine)[0].max() > 5 * bound


def test_voxel_dedup_keeps_one_point_per_voxel():
    rng = np.random.default_rng(7)
    p = rng.uniform(0, 0.03, (5000, 3))
    out = hp.voxel_dedup(p, 0.01)
    assert len(out) == 27
    assert np.all(np.isin(out, p).all(axis=1))  # real points, not voxel centres


def test_points_out_of_reach_of_the_active_cells_are_culled_without_changing_a_result(cache):
    """A mask of a few cells in one corner of a wide grid culls the points to the corner's rectangle: the
    depths at the active cells are the unmasked search's (which culls to the whole grid), bit for bit."""
    from wrt_drake.geometry.penetration import active_mask, active_span, candidate_points

    geom, g = grid("box", cache)
    lo, hi = geom.bounds
    xs, ys, thetas = np.linspace(-0.15, 0.15, 13), np.linspace(-0.15, 0.15, 11), np.linspace(-0.6, 0.6, 7)
    rng = np.random.default_rng(8)
    # points over the whole grid's reach: about every pose of the grid has some penetration
    pts = rng.uniform(lo + [-0.15, -0.15, 0.0], hi + [0.15, 0.15, 0.0], (4000, 3))
    full = max_penetration(pts, xs, ys, thetas, g)
    assert np.mean(full > 0) > 0.9
    corner = np.zeros(full.shape, dtype=bool)
    corner[:3, 8:, [1, 4]] = True
    corner[1, 9, 6] = True
    span_x, span_y = active_span(xs, ys, *active_mask(corner, corner.shape))
    assert np.array_equal(span_x, xs[:3]) and np.array_equal(span_y, ys[8:])
    assert len(candidate_points(pts, span_x, span_y, g)) < 0.7 * len(candidate_points(pts, xs, ys, g))
    masked = max_penetration(pts, xs, ys, thetas, g, active=corner)
    assert np.array_equal(masked, np.where(corner, full, 0.0))
    assert np.array_equal(max_penetration(pts, xs, ys, thetas, g, active=np.zeros_like(corner)), np.zeros(full.shape))

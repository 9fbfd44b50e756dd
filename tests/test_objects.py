"""Tests of the object layer: YAML specs, geometry, convex pieces and SDF models."""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh
import yaml

from wrt_drake.objects import (
    BrokenMeshError,
    ObjectSpecError,
    UnknownObjectError,
    build_geometry,
    list_objects,
    load_object,
    object_dir,
    object_geometry,
    object_sdf,
)
from wrt_drake.objects import geometry as geometry_module
from wrt_drake.poses import rotation_rpy

EXAMPLE = object_dir() / "examples" / "l_block.yaml"
PAPER_OBJECTS = {"can", "cup", "tea_box", "box", "cooler", "giant_tea_cup", "brita_pitcher", "power_drill"}
ALL_OBJECTS = list_objects() + [str(EXAMPLE)]


@pytest.fixture(autouse=True)
def tmp_cache(tmp_path_factory, monkeypatch):
    """Every test gets its own empty cache folder."""
    root = tmp_path_factory.mktemp("cache")
    monkeypatch.setenv("WRT_DRAKE_CACHE", str(root))
    return root


# ----------------------------------------------------------------------------------------------
# Independent volume estimate: Monte-Carlo with analytic inside-tests of each piece.


def _inside_piece(piece, p):
    """Boolean mask of points ``p`` (in the piece's own frame) inside the exact primitive."""
    if piece.kind == "box":
        return np.all(np.abs(p) <= np.asarray(piece.size_m) / 2, axis=1)
    if piece.kind == "sphere":
        return np.linalg.norm(p, axis=1) <= piece.radius_m
    if piece.kind == "cylinder":
        return (np.hypot(p[:, 0], p[:, 1]) <= piece.radius_m) & (np.abs(p[:, 2]) <= piece.length_m / 2)
    if piece.kind == "capsule":
        z = np.clip(p[:, 2], -piece.length_m / 2, piece.length_m / 2)
        return np.linalg.norm(p - np.c_[0 * z, 0 * z, z], axis=1) <= piece.radius_m
    raw = trimesh.load(piece.file, force="mesh")  # the file as drawn, unscaled
    q = p / np.asarray(piece.scale)
    if raw.is_convex:  # half-space test against every face plane
        normals, origins = raw.face_normals, raw.triangles[:, 0]
        return np.all(np.einsum("nfk,fk->nf", q[:, None, :] - origins[None], normals) <= 1e-12, axis=1)
    mask = np.all((q >= raw.bounds[0]) & (q <= raw.bounds[1]), axis=1)
    mask[mask] = raw.contains(q[mask])
    return mask


def monte_carlo_volume(spec, X_O_authored, bounds, n=400_000, seed=1):
    """Volume of the union of the exact pieces, by uniform sampling of a padded box around ``bounds``."""
    rng = np.random.default_rng(seed)
    lo, hi = bounds[0] - 0.005, bounds[1] + 0.005
    pts_O = rng.uniform(lo, hi, size=(n, 3))
    X_authored_O = np.linalg.inv(X_O_authored)
    pts_A = pts_O @ X_authored_O[:3, :3].T + X_authored_O[:3, 3]
    hit = np.zeros(n, dtype=bool)
    for piece in spec.pieces:
        X_PA = np.linalg.inv(piece.pose.matrix())
        hit |= _inside_piece(piece, pts_A @ X_PA[:3, :3].T + X_PA[:3, 3])
    return float(np.prod(hi - lo) * hit.mean())


# ----------------------------------------------------------------------------------------------
# Bundled objects.


def test_list_objects_has_the_paper_objects_and_two_more():
    names = set(list_objects())
    assert PAPER_OBJECTS <= names
    assert len(names) == 10
    for name in names - PAPER_OBJECTS:
        assert load_object(name).why, f"{name} must say why it was chosen"


@pytest.mark.parametrize("name", ALL_OBJECTS)
def test_object_geometry(name):
    spec = load_object(name)
    geo = object_geometry(spec)
    assert geo.mesh.is_watertight and geo.mesh.is_winding_consistent
    assert geo.mesh.body_count == 1
    assert geo.bounds[0, 2] == pytest.approx(0.0, abs=1e-6)
    lo, hi = geo.bounds
    assert np.all(geo.center_of_mass > lo) and np.all(geo.center_of_mass < hi)
    n = 100_000 if spec.has_mesh else 400_000  # ray-cast inside tests of non-convex meshes are slow
    expected = monte_carlo_volume(spec, geo.X_O_authored, geo.bounds, n=n)
    assert geo.volume == pytest.approx(expected, rel=0.03)
    assert geo.mass_kg == spec.mass_kg
    eig = np.linalg.eigvalsh(geo.inertia)
    assert np.all(eig > 0) and eig[2] <= eig[0] + eig[1] + 1e-12  # a physical inertia
    # O's origin is below the natural centre: inside the footprint's bounding box
    assert lo[0] < 0 < hi[0] and lo[1] < 0 < hi[1]


def test_analytic_volumes_and_masses():
    can = object_geometry(load_object("can"))
    assert can.volume == pytest.approx(np.pi * 0.033**2 * 0.122, rel=0.005)
    assert can.center_of_mass == pytest.approx([0, 0, 0.061], abs=1e-4)
    # inertia of a solid cylinder about its centre
    m, r, h = 0.37, 0.033, 0.122
    assert np.diag(can.inertia) == pytest.approx([m * (3 * r**2 + h**2) / 12] * 2 + [m * r**2 / 2], rel=0.01)
    tea = object_geometry(load_object("tea_box"))
    # four overlapping quarters: their boolean union is the box, exact to the mesh arithmetic (~1e-8)
    assert tea.volume == pytest.approx(0.075 * 0.065 * 0.125, rel=1e-6)
    tob = object_geometry(load_object("toblerone"))
    assert tob.volume == pytest.approx(np.sqrt(3) / 4 * 0.065**2 * 0.21, rel=1e-6)
    # standing on end, the 65 mm side along x and the triangle's 56 mm height along y
    h = 0.065 * np.sqrt(3) / 2
    assert tob.bounds == pytest.approx(np.array([[-0.0325, -h / 2, 0], [0.0325, h / 2, 0.21]]), abs=1e-6)


def _hand_point(X_OH, z):
    return X_OH[:3, :3] @ np.array([0.0, 0.0, z]) + X_OH[:3, 3]


@pytest.mark.parametrize("name", ALL_OBJECTS)
def test_goal_grasp_encloses_the_object(name):
    spec = load_object(name)
    geo = object_geometry(spec)
    X_OH = spec.goal_grasp.X_OH()
    R = X_OH[:3, :3]
    # H y (the squeeze direction) horizontal; H z horizontal (side grasp) or pointing down (top grasp)
    assert abs(R[2, 1]) < 1e-9
    assert abs(R[2, 2]) < 1e-9 or R[2, 2] == pytest.approx(-1.0)
    # palm centre (z = 0.08 in H) outside the object or touching it (the can's palm rests on it);
    # trimesh: positive inside, negative outside
    assert geo.signed_distance(_hand_point(X_OH, 0.080))[0] <= 1e-9
    # the palm disc (radius 45 mm) does not penetrate the object either
    a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    disc = [X_OH[:3, :3] @ [r * np.cos(t), r * np.sin(t), 0.08] + X_OH[:3, 3] for r in (0.02, 0.045) for t in a]
    assert geo.signed_distance(np.array(disc)).max() <= 1e-9
    # the grasp centre is near the object, and the fingers' reach along H z passes through it
    assert geo.signed_distance(_hand_point(X_OH, 0.12))[0] > -0.03
    depths = np.linspace(0.085, 0.16, 76)
    sd = geo.signed_distance(np.array([_hand_point(X_OH, z) for z in depths]))
    assert np.any(sd > 0)
    # the object's width across the grasp (along H y, at the first depth inside) is below 0.2 m
    z_in = depths[np.argmax(sd > 0)] + 0.005
    ys = np.linspace(-0.2, 0.2, 401)
    line = np.array([R @ [0.0, y, z_in] + X_OH[:3, 3] for y in ys])
    inside = ys[geo.signed_distance(line) > 0]
    assert inside.size and inside.max() - inside.min() < 0.2
    # the hand stays clear of the table
    assert X_OH[2, 3] > 0.04


def _closing_contacts(spec, step=0.02):
    """Close each finger of the BarrettHand (tip coupled at 1/3) from open, with the palm at X_OH, until
    it first touches something; return {finger: (what it touched, contact point in H)}, plus the
    contacts of the open hand under "open". Uses Drake and the robot layer's hand model."""
    pydrake_all = pytest.importorskip("pydrake.all")
    try:
        from wrt_drake.robot import barrett

        hand_sdf, package = barrett.model_path("bhand.sdf"), barrett.model_path("package.xml")
    except (ImportError, FileNotFoundError, AttributeError) as err:
        pytest.skip(f"hand model not available: {err}")
    geo = object_geometry(spec)
    X_OH = spec.goal_grasp.X_OH()
    builder = pydrake_all.DiagramBuilder()
    plant, scene_graph = pydrake_all.AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = pydrake_all.Parser(plant)
    parser.package_map().AddPackageXml(str(package))
    hand = parser.AddModels(str(hand_sdf))[0]
    obj = parser.AddModelsFromString(object_sdf(spec, geo), "sdf")[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("object", obj))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(barrett.HAND_PALM_BODY, hand),
                     pydrake_all.RigidTransform(X_OH))
    table = plant.RegisterCollisionGeometry(plant.world_body(), pydrake_all.RigidTransform([0, 0, -0.01]),
                                            pydrake_all.Box(2, 2, 0.02), "table",
                                            pydrake_all.CoulombFriction(0.5, 0.5))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    object_ids = set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("object", obj)))
    inspector = scene_graph.model_inspector()
    X_HO = np.linalg.inv(X_OH)

    def touching(finger, q):
        for name in barrett.HAND_JOINT_NAMES:
            value = np.radians(spec.goal_grasp.spread_deg) if "spread" in name else 0.0
            if name.startswith(finger or "-") and "inner" in name:
                value = q
            if name.startswith(finger or "-") and "tip" in name:
                value = min(q / 3.0, 0.84)
            plant.GetJointByName(name, hand).set_angle(plant_context, value)
        query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
        found = []
        for pair in query.ComputePointPairPenetration():
            ids = {pair.id_A, pair.id_B}
            what = "object" if ids & object_ids else "table" if table in ids else None
            if what is None:
                continue
            hand_id = (ids - object_ids - {table}).pop()
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(hand_id)).name()
            p_H = X_HO[:3, :3] @ (0.5 * (pair.p_WCa + pair.p_WCb)) + X_HO[:3, 3]
            found.append((what, body, p_H))
        return found

    result = {"open": touching(None, 0.0)}
    for finger in ("f1", "f2", "f3"):
        result[finger] = None
        for q in np.arange(0.0, 2.44, step):
            hits = [h for h in touching(finger, q) if h[1].startswith(finger)]
            if hits:
                result[finger] = hits[0]
                break
    return result


@pytest.mark.parametrize("name", ALL_OBJECTS)
def test_closing_fingers_enclose_the_object(name):
    """With the palm at X_OH the open hand touches nothing; each closing finger then stops on the object
    (not the table, not nothing), F3 on the +y side of H and F1/F2 on the -y side."""
    # Contact points lie where the fingertips or inner links stop, 0.08-0.2 m along H z.
    result = _closing_contacts(load_object(name))
    assert result["open"] == []
    for finger, side in (("f1", -1), ("f2", -1), ("f3", +1)):
        hit = result[finger]
        assert hit is not None, f"{finger} closes without touching anything"
        what, body, p_H = hit
        assert what == "object", f"{finger} ({body}) hits the {what} first"
        # hook grasps (cooler bar) meet under the bar at y ~ 0; otherwise each finger stays on its side
        assert side * p_H[1] > -0.005, f"{finger} touches the object on the wrong side: {p_H}"
        assert 0.08 < p_H[2] < 0.2


def test_goal_grasp_start_pose():
    grasp = load_object("can").goal_grasp
    start, goal = grasp.X_OH_start(), grasp.X_OH()
    assert np.allclose(start[:3, :3], goal[:3, :3])
    # the can is approached along H (1, 0, 1) / sqrt 2 = (+x_O - z_O) / sqrt 2, from 0.15 m back and above
    d = 0.15 / np.sqrt(2)
    assert start[:3, 3] == pytest.approx(goal[:3, 3] - [d, 0, -d])


def _count_collision_shapes(spec):
    """Collision shapes expected for ``spec``: one per primitive plus the cached convex parts of meshes."""
    count = 0
    for piece in spec.pieces:
        count += len(geometry_module.convex_parts(piece.file, piece.scale)) if piece.kind == "mesh" else 1
    return count


@pytest.mark.parametrize("name", ALL_OBJECTS)
def test_sdf_parses_in_drake(name):
    pydrake_all = pytest.importorskip("pydrake.all")
    spec = load_object(name)
    geo = object_geometry(spec)
    sdf = object_sdf(spec, geo)
    builder = pydrake_all.DiagramBuilder()
    plant, scene_graph = pydrake_all.AddMultibodyPlantSceneGraph(builder, 0.001)
    models = pydrake_all.Parser(plant).AddModelsFromString(sdf, "sdf")
    plant.Finalize()
    assert len(models) == 1 and plant.GetModelInstanceName(models[0]) == spec.name
    body = plant.GetBodyByName("object", models[0])
    assert len(plant.GetCollisionGeometriesForBody(body)) == _count_collision_shapes(spec)
    assert body.default_mass() == pytest.approx(spec.mass_kg)
    inertia = body.default_spatial_inertia()
    assert inertia.get_com() == pytest.approx(geo.center_of_mass, abs=1e-9)
    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        props = inspector.GetProximityProperties(gid)
        assert props.GetProperty("material", "coulomb_friction").static_friction() == pytest.approx(spec.friction)
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus") == pytest.approx(spec.hydroelastic_modulus_pa)
    builder.Build()  # hydroelastic representations must be constructible


def test_science_layer_modules_do_not_import_pydrake():
    code = ("import sys, wrt_drake.objects as o; o.object_sdf(o.load_object('can'), "
            "o.object_geometry(o.load_object('can'))); assert 'pydrake' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# ----------------------------------------------------------------------------------------------
# Strict loader.


def _write_variant(tmp_path, mutate, name="variant.yaml"):
    data = yaml.safe_load((object_dir() / "cooler.yaml").read_text())
    data = copy.deepcopy(data)
    mutate(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "mutate, expected",
    [
        (lambda d: d.update(colour="red"), "variant.yaml: colour: unknown key"),
        (lambda d: d["pieces"][1].update(radius_m=0.1), "variant.yaml: pieces[1].radius_m: unknown key"),
        (lambda d: d["goal_grasp"]["tolerance"].update(z_m=0.1), "goal_grasp.tolerance.z_m: unknown key"),
        (lambda d: d.pop("mass_kg"), "variant.yaml: mass_kg: required key is missing"),
        (lambda d: d["pieces"][4].pop("radius_m"), "variant.yaml: pieces[4].radius_m: required key is missing"),
        (lambda d: d["goal_grasp"].pop("tolerance"), "goal_grasp.tolerance: required key is missing"),
        (lambda d: d["pieces"][4].update(radius_m=-0.01), "variant.yaml: pieces[4].radius_m: must be > 0"),
        (lambda d: d["pieces"][0].update(size_m=[0.1, 0, 0.1]), "pieces[0].size_m[1]: must be > 0"),
        (lambda d: d["pieces"][0].update(size_m=[0.1, 0.1]), "pieces[0].size_m: expected a list of 3 values"),
        (lambda d: d["pieces"][0].update(kind="cone"), "pieces[0].kind: must be one of"),
        (lambda d: d.update(mass_kg="heavy"), "variant.yaml: mass_kg: expected a number"),
        (lambda d: d.update(rotational_symmetry="yes"), "rotational_symmetry: expected true or false"),
        (lambda d: d.update(symmetry_order=0), "variant.yaml: symmetry_order: must be a whole number"),
        (lambda d: d.update(symmetry_order=2.5), "variant.yaml: symmetry_order: expected"),
        (lambda d: d.update(rotational_symmetry=True, symmetry_order=3),
         "symmetry_order: 3 with rotational_symmetry: true"),
        (lambda d: d.update(pieces=[]), "variant.yaml: pieces: must be a non-empty list"),
        (lambda d: d["goal_grasp"].update(spread_deg=200), "goal_grasp.spread_deg: must be within"),
        (lambda d: d.update(resting={"origin": "middle"}), "resting.origin: must be one of"),
        (lambda d: d.update(mass_kg=float("nan")), "variant.yaml: mass_kg: must be finite"),
        (lambda d: d["pieces"][0].pop("kind"), "variant.yaml: pieces[0].kind: required key is missing"),
        (lambda d: d.update(resting={"rpy": [0, 0, 0]}), "resting.rpy: unknown key (did you mean 'rpy_deg'?"),
        (lambda d: d["goal_grasp"]["approach"].update(direction=[0, 0, 0]), "direction: must be a non-zero vector"),
        (lambda d: d["pieces"][0].update(kind="mesh", file="thing.ply"), "pieces[0].size_m: unknown key"),
        (lambda d: d["pieces"].__setitem__(0, {"kind": "mesh", "file": "thing.ply"}),
         "pieces[0].file: must be an OBJ or STL file"),
        (lambda d: d["pieces"].__setitem__(0, {"kind": "mesh", "file": "a.obj", "scale": [1, -1, 1]}),
         "pieces[0].scale[1]: must be > 0"),
        (lambda d: d["pieces"].__setitem__(0, {"kind": "mesh", "file": "a.obj", "scale": "big"}),
         "pieces[0].scale: expected a list or a number, got 'big'"),
    ],
)
def test_bad_specs_name_the_file_and_key(tmp_path, mutate, expected):
    with pytest.raises(ObjectSpecError) as err:
        load_object(_write_variant(tmp_path, mutate))
    assert expected in str(err.value)


def test_floating_pieces_are_rejected(tmp_path):
    path = _write_variant(tmp_path, lambda d: d["pieces"][4]["xyz_m"].__setitem__(2, 0.6))
    with pytest.raises(ObjectSpecError, match="separate solids"):
        build_geometry(load_object(path))
    path = _write_variant(tmp_path, lambda d: [p["xyz_m"].__setitem__(2, p["xyz_m"][2] + 0.01)
                                               for p in d["pieces"]])
    with pytest.raises(ObjectSpecError, match="lowest point"):
        build_geometry(load_object(path))


def test_a_declared_symmetry_is_checked_against_the_solid():
    """The toblerone's triangle turns into itself by 120 deg about its centroid, not by 90 or 180 deg; the
    box by 180 deg but not 90. The axis is the centroid, off the bounding-box centre for the triangle."""
    from dataclasses import replace

    toblerone, box = load_object("toblerone"), load_object("box")
    assert toblerone.symmetry_order == 3
    axis = build_geometry(toblerone).symmetry_axis_xy
    side = 0.065                                          # the triangle's centroid is a third of its height
    assert np.allclose(np.abs(axis), [0.0, side * np.sqrt(3) / 2 * (1 / 2 - 1 / 3)], atol=1e-4)
    for spec, order in ((toblerone, 2), (toblerone, 4), (box, 4)):
        with pytest.raises(ObjectSpecError, match=f"symmetry_order: {order}: turning the solid by .* mm off"):
            build_geometry(replace(spec, symmetry_order=order))
    assert build_geometry(replace(box, symmetry_order=2)).volume == pytest.approx(build_geometry(box).volume)


def test_unknown_object_lists_the_available_names():
    with pytest.raises(UnknownObjectError) as err:
        load_object("teapot")
    message = str(err.value)
    assert "teapot" in message
    for name in list_objects():
        assert name in message


def test_defaults():
    spec = load_object(EXAMPLE)
    assert spec.friction == 0.6 and spec.goal_grasp.spread_deg == 0.0
    assert spec.goal_grasp.approach.direction == (0.0, 0.0, 1.0)
    assert spec.goal_grasp.approach.distance_m == 0.10
    assert load_object("can").rotational_symmetry and not load_object("box").rotational_symmetry
    assert load_object("tea_box").friction == 0.5


def test_rpy_convention_matches_drake():
    pydrake_math = pytest.importorskip("pydrake.math")
    rpy = np.radians([20.0, -35.0, 110.0])
    drake = pydrake_math.RollPitchYaw(rpy).ToRotationMatrix().matrix()
    assert np.allclose(rotation_rpy(*rpy), drake)


# ----------------------------------------------------------------------------------------------
# User meshes.


def _cube_mesh():
    return trimesh.creation.box(extents=[0.05, 0.05, 0.05])


def _mesh_object_yaml(tmp_path, mesh_file):
    data = {
        "name": "user_thing",
        "description": "test object",
        "mass_kg": 0.2,
        "resting": {"rpy_deg": [0, 0, 0]},
        "pieces": [{"kind": "mesh", "file": mesh_file.name}],
        "goal_grasp": {"xyz_m": [-0.11, 0, 0.05], "rpy_deg": [0, 90, 0],
                       "tolerance": {"x_m": 0.01, "y_m": 0.01, "theta_deg": 5}},
    }
    path = tmp_path / "user_thing.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_non_watertight_mesh_is_rejected(tmp_path):
    cube = _cube_mesh()
    holed = trimesh.Trimesh(cube.vertices, cube.faces[2:], process=False)  # one square face removed
    path = tmp_path / "holed_cube.obj"
    path.write_text(trimesh.exchange.obj.export_obj(holed))
    with pytest.raises(BrokenMeshError, match=r"holed_cube\.obj: not watertight: 4 open edges"):
        geometry_module.load_user_mesh(path)
    with pytest.raises(BrokenMeshError, match=r"holed_cube\.obj: not watertight"):
        build_geometry(load_object(_mesh_object_yaml(tmp_path, path)))


@pytest.mark.parametrize("suffix", [".obj", ".stl"])
def test_garbage_file_is_rejected(tmp_path, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(np.random.default_rng(0).bytes(4000))
    with pytest.raises(BrokenMeshError, match=rf"garbage\{suffix}: cannot be read"):
        geometry_module.load_user_mesh(path)
    text = tmp_path / f"words{suffix}"
    text.write_text("this is not a mesh\n")
    with pytest.raises(BrokenMeshError, match=rf"words\{suffix}: cannot be read.*(empty|mesh)"):
        geometry_module.load_user_mesh(text)
    with pytest.raises(BrokenMeshError, match="missing.obj: cannot be read"):
        geometry_module.load_user_mesh(tmp_path / "missing.obj")


def test_winding_and_volume_problems_are_rejected(tmp_path):
    cube = _cube_mesh()
    faces = cube.faces.copy()
    faces[0] = faces[0][::-1]
    path = tmp_path / "flipped_one.obj"
    path.write_text(trimesh.exchange.obj.export_obj(trimesh.Trimesh(cube.vertices, faces, process=False)))
    with pytest.raises(BrokenMeshError, match="flipped_one.obj: inconsistent winding"):
        geometry_module.load_user_mesh(path)
    path = tmp_path / "inside_out.obj"
    path.write_text(trimesh.exchange.obj.export_obj(
        trimesh.Trimesh(cube.vertices, cube.faces[:, ::-1], process=False)))
    with pytest.raises(BrokenMeshError, match="inside_out.obj: zero or negative volume"):
        geometry_module.load_user_mesh(path)
    vertices = np.vstack([cube.vertices, cube.vertices[:1]])
    faces = np.vstack([cube.faces, [[0, 1, 8]]])  # a sliver: vertex 8 coincides with vertex 0
    path = tmp_path / "sliver.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in vertices)
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces))
    with pytest.raises(BrokenMeshError, match="sliver.obj: has 1 degenerate"):
        geometry_module.load_user_mesh(path)


def test_stl_mesh_object_loads_and_is_placed(tmp_path):
    box = trimesh.creation.box(extents=[0.04, 0.06, 0.10])
    box.apply_translation([1.0, 2.0, 3.0])
    path = tmp_path / "brick.stl"
    path.write_bytes(trimesh.exchange.stl.export_stl(box))
    geo = build_geometry(load_object(_mesh_object_yaml(tmp_path, path)))
    assert geo.bounds == pytest.approx(np.array([[-0.02, -0.03, 0], [0.02, 0.03, 0.10]]), abs=1e-6)  # STL is float32
    assert len(geo.collision) == 1  # convex: its own hull, no CoACD


def test_example_mesh_object_decomposition_is_cached(tmp_cache, monkeypatch):
    spec = load_object(EXAMPLE)
    (piece,) = spec.pieces
    assert piece.file.suffix == ".obj" and piece.scale == (0.001, 0.001, 0.001)
    first = geometry_module.convex_parts(piece.file, piece.scale)
    assert len(first) >= 2  # the L is not convex: CoACD split it
    indexes = list((tmp_cache / "convex").glob("*.json"))
    assert len(indexes) == 1
    assert [p.name for p in first] == json.loads(indexes[0].read_text())["parts"]
    assert all(p.is_file() and p.parent == tmp_cache / "convex" for p in first)
    contents = [p.read_bytes() for p in first]

    import coacd

    def no_coacd(*args, **kwargs):
        raise AssertionError("CoACD ran although the decomposition was cached")

    monkeypatch.setattr(coacd, "run_coacd", no_coacd)
    second = geometry_module.convex_parts(piece.file, piece.scale)
    assert second == first and [p.read_bytes() for p in second] == contents
    # the convex parts cover the block: their total volume is close to the block's
    parts = [trimesh.load(p, force="mesh") for p in second]
    assert all(p.is_convex for p in parts)
    geo = build_geometry(spec)
    assert sum(p.volume for p in parts) == pytest.approx(geo.volume, rel=0.1)
    assert [s.file for s in geo.collision] == first


def test_mesh_paths_resolve_against_the_object_file(tmp_path):
    (tmp_path / "sub").mkdir()
    mesh = tmp_path / "sub" / "cube.obj"
    mesh.write_text(trimesh.exchange.obj.export_obj(_cube_mesh()))
    data = yaml.safe_load(_mesh_object_yaml(tmp_path, mesh).read_text())
    data["pieces"][0].update(file="sub/cube.obj", scale=2)
    path = tmp_path / "relative.yaml"
    path.write_text(yaml.safe_dump(data))
    (piece,) = load_object(path).pieces
    assert piece.file == mesh.resolve() and piece.scale == (2.0, 2.0, 2.0)
    assert piece.pose.xyz_m == (0.0, 0.0, 0.0) and piece.name is None

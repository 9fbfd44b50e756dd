"""Tests of the Barrett models: generated SDF files vs barrett.py, parsed with Drake."""

from __future__ import annotations

import math

import numpy as np

from wrt_drake import poses
import pytest
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (AddMultibodyPlant, MultibodyPlant,
                                     MultibodyPlantConfig)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from wrt_drake.robot import barrett as B
from wrt_drake.robot import drake_helpers as H
from wrt_drake.robot.generate_models import generate_all, write_models

RNG = np.random.default_rng(1234)


# ------------------------------------------------------------------------------- fixtures


def _plant(time_step: float = 0.0):
    plant = MultibodyPlant(time_step)
    sg = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(sg)
    return plant, sg


@pytest.fixture(scope="module")
def arm_and_hand():
    """WAM welded to world at identity, hand welded at wam_hand_mount."""
    plant, sg = _plant()
    parser = H.make_parser(plant)
    wam = H.add_wam(plant, parser=parser)
    hand = H.add_bhand(plant, parser=parser)
    H.weld_hand(plant, hand, plant.GetFrameByName("wam_hand_mount", wam))
    plant.Finalize()
    return plant, sg, wam, hand


@pytest.fixture(scope="module")
def hand_only():
    """Hand welded to world at identity (world frame == H), with a SceneGraph in a diagram."""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    hand = H.add_bhand(plant)
    H.weld_hand(plant, hand, plant.world_frame())
    plant.Finalize()
    diagram = builder.Build()
    return plant, sg, hand, diagram


def _X(plant, ctx, frame_name, instance) -> np.ndarray:
    return plant.GetFrameByName(frame_name, instance).CalcPoseInWorld(ctx).GetAsMatrix4()


def _set_hand(plant, ctx, hand, q: dict):
    for name in B.HAND_JOINT_NAMES:
        plant.GetJointByName(name, hand).set_angle(ctx, q.get(name, 0.0))


def _tips(plant, ctx, hand) -> dict[int, np.ndarray]:
    return {i: _X(plant, ctx, f"f{i}_tip_frame", hand)[:3, 3] for i in B.FINGERS}


# ------------------------------------------------------------------------------- files


def test_committed_models_equal_generator_output(tmp_path):
    written = write_models(tmp_path)
    assert sorted(p.name for p in written) == sorted(B.MODEL_FILES)
    for name, text in generate_all().items():
        assert (tmp_path / name).read_text() == text
        assert B.model_path(name).read_text() == text, f"models/{name} is stale: regenerate"


def test_model_path_is_absolute_and_checked():
    p = B.model_path("bhand.sdf")
    assert p.is_absolute() and p.is_file() and p.parent.name == "models"
    with pytest.raises(FileNotFoundError):
        B.model_path("no_such_model.sdf")
    with pytest.raises(ValueError):
        B.model_path("../pyproject.toml")


@pytest.mark.parametrize("name,n_act,bodies", [
    ("bhand.sdf", 8, ["bhand_palm", "f1_knuckle_link", "f3_inner_link", "f2_tip_link"]),
    ("wam7.sdf", 7, list(B.WAM_LINK_NAMES)),
    ("hand_gantry.sdf", 6, ["gantry_root", "gantry_end"]),
])
def test_each_file_parses(name, n_act, bodies):
    plant, _ = _plant()
    parser = H.make_parser(plant)
    (inst,) = parser.AddModels(str(B.model_path(name)))
    # Also resolvable through the package map.
    (inst2,) = H.make_parser(plant, prefix="again").AddModels(
        url=f"package://{B.MODELS_PACKAGE}/{name}")
    plant.Finalize()
    assert plant.num_actuators(inst) == n_act
    for b in bodies:
        assert plant.HasBodyNamed(b, inst) and plant.HasBodyNamed(b, inst2)
    for j in plant.GetJointIndices(inst):
        joint = plant.get_joint(j)
        if joint.num_velocities() == 1:  # every 1-dof joint is actuated
            assert any(plant.get_joint_actuator(a).joint().index() == j
                       for a in plant.GetJointActuatorIndices(inst)), joint.name()


# ------------------------------------------------------------------------------- WAM


def test_wam_fk_matches_dh(arm_and_hand):
    plant, _, wam, hand = arm_and_hand
    ctx = plant.CreateDefaultContext()
    qs = [np.zeros(7), B.WAM_HOME_Q] + [RNG.uniform(B.WAM_LOWER_LIMITS, B.WAM_UPPER_LIMITS)
                                         for _ in range(10)]
    for q in qs:
        plant.SetPositions(ctx, wam, q)
        X_WH = _X(plant, ctx, "bhand_palm", hand)
        np.testing.assert_allclose(X_WH, B.wam_forward_kinematics(q), atol=1e-9)
        # Every link frame is the DH frame.
        for i, X in enumerate(B.wam_link_poses(q)[1:], start=1):
            np.testing.assert_allclose(_X(plant, ctx, f"wam_link_{i}", wam), X, atol=1e-9)


def test_wam_fk_known_values():
    # Straight up: hand 0.346 + 0.55 + 0.30 + 0.06 above the base, aligned with it.
    np.testing.assert_allclose(B.wam_forward_kinematics(np.zeros(7)),
                               poses.transform(p=(0, 0, 1.256)), atol=1e-12)
    # J1 rotates everything about base z.
    X = B.wam_forward_kinematics([0.7, 0.5, 0, 1.0, 0, 0, 0])
    X0 = B.wam_forward_kinematics([0.0, 0.5, 0, 1.0, 0, 0, 0])
    np.testing.assert_allclose(X, poses.transform(poses.rotation_z(0.7)) @ X0, atol=1e-12)


def test_wam_limits_equal_spec(arm_and_hand):
    plant, _, wam, _ = arm_and_hand
    for k, name in enumerate(B.WAM_JOINT_NAMES):
        j = plant.GetJointByName(name, wam)
        assert j.position_lower_limits()[0] == pytest.approx(B.WAM_LOWER_LIMITS[k])
        assert j.position_upper_limits()[0] == pytest.approx(B.WAM_UPPER_LIMITS[k])
        assert j.velocity_upper_limits()[0] == pytest.approx(B.WAM_VELOCITY_LIMITS[k])
    spec = {"wam_joint_1": (-2.6, 2.6), "wam_joint_2": (-2.0, 2.0), "wam_joint_4": (-0.9, 3.14),
            "wam_joint_5": (-4.76, 1.24), "wam_joint_7": (-3.0, 3.0)}
    for name, (lo, hi) in spec.items():
        j = plant.GetJointByName(name, wam)
        assert (j.position_lower_limits()[0], j.position_upper_limits()[0]) == (lo, hi)
    assert np.all(B.WAM_HOME_Q >= B.WAM_LOWER_LIMITS) and np.all(B.WAM_HOME_Q <= B.WAM_UPPER_LIMITS)
    assert plant.CalcTotalMass(plant.CreateDefaultContext(), [wam]) == pytest.approx(
        B.WAM_LINK_MASSES.sum())


# ------------------------------------------------------------------------------- hand


def test_hand_limits_and_mass(hand_only):
    plant, _, hand, _ = hand_only
    lims = {"spread": (0.0, math.pi), "inner": (0.0, 2.44), "tip": (0.0, 0.84)}
    for name in B.HAND_JOINT_NAMES:
        j = plant.GetJointByName(name, hand)
        lo, hi = lims[name.split("_")[1]]
        assert j.position_lower_limits()[0] == pytest.approx(lo)
        assert j.position_upper_limits()[0] == pytest.approx(hi)
    ctx = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(ctx, [hand]) == pytest.approx(1.2, abs=0.15)
    finger = [plant.GetBodyByName(n, hand).default_mass()
              for n in ("f1_knuckle_link", "f1_inner_link", "f1_tip_link")]
    assert sum(finger) == pytest.approx(0.179, abs=1e-9)
    assert B.TIP_COUPLING_RATIO * B.INNER_LIMITS[1] <= B.TIP_LIMITS[1]


def test_hand_open_pose(hand_only):
    plant, _, hand, _ = hand_only
    ctx = plant.CreateDefaultContext()
    _set_hand(plant, ctx, hand, {})
    tips = _tips(plant, ctx, hand)
    for i, p in tips.items():
        assert math.hypot(p[0], p[1]) == pytest.approx(0.155, abs=0.008)
        assert p[2] - B.PALM_SURFACE_Z == pytest.approx(0.034, abs=0.008)
    assert tips[1][1] < -0.1 and tips[2][1] < -0.1 and tips[3][1] > 0.1  # F1/F2 on -y, F3 +y
    assert tips[1][0] < 0 < tips[2][0]
    for i in (1, 2):
        assert np.linalg.norm(tips[i] - tips[3]) == pytest.approx(0.31, abs=0.015)
    # Frame placement: J2 axes where the spec says.
    for i, p in {1: (-0.025, -0.05), 2: (0.025, -0.05), 3: (0.0, 0.05)}.items():
        np.testing.assert_allclose(_X(plant, ctx, f"f{i}_inner_link", hand)[:3, 3],
                                   (*p, B.INNER_AXIS_Z), atol=1e-12)


def test_hand_kinematics_match_numpy(hand_only):
    plant, _, hand, _ = hand_only
    ctx = plant.CreateDefaultContext()
    for _ in range(5):
        q = {n: RNG.uniform(0.0, 2.0) for n in B.HAND_JOINT_NAMES}
        _set_hand(plant, ctx, hand, q)
        for i in B.FINGERS:
            P = B.hand_finger_poses(q, i)
            np.testing.assert_allclose(_X(plant, ctx, f"f{i}_tip_frame", hand), P["tip"],
                                       atol=1e-12)
            np.testing.assert_allclose(_X(plant, ctx, f"f{i}_ft_sensor", hand),
                                       P["T"] @ B.X_T_FT, atol=1e-12)


def test_closing_moves_tips_up_and_inward(hand_only):
    plant, _, hand, _ = hand_only
    ctx = plant.CreateDefaultContext()
    prev = None
    for a in np.linspace(0.0, 0.9, 6):  # beyond ~1.2 rad the tips curl down over the palm
        _set_hand(plant, ctx, hand, {f"f{i}_{k}": a * (1 if k == "inner" else B.TIP_COUPLING_RATIO)
                                     for i in B.FINGERS for k in ("inner", "tip")})
        tips = _tips(plant, ctx, hand)
        if prev is not None:
            for i in B.FINGERS:
                assert tips[i][2] > prev[i][2] + 1e-3  # toward +z
                assert abs(tips[i][1]) < abs(prev[i][1]) - 1e-3  # toward the palm axis
        prev = tips
    # Over the full range the tips keep approaching the palm axis.
    _set_hand(plant, ctx, hand, {f"f{i}_inner": 2.0 for i in B.FINGERS})
    assert all(abs(t[1]) < abs(prev[i][1]) for i, t in _tips(plant, ctx, hand).items())
    # Tip joint alone also closes (curls toward the palm side).
    _set_hand(plant, ctx, hand, {})
    z0 = _tips(plant, ctx, hand)[3]
    _set_hand(plant, ctx, hand, {"f3_tip": 0.5})
    z1 = _tips(plant, ctx, hand)[3]
    assert z1[2] > z0[2] and z1[1] < z0[1]


def test_spread_is_mirrored(hand_only):
    plant, _, hand, _ = hand_only
    ctx = plant.CreateDefaultContext()
    for s in (0.3, math.pi / 2, 2.5):
        _set_hand(plant, ctx, hand, {"f1_spread": s, "f2_spread": s, "f1_inner": 0.4,
                                     "f2_inner": 0.4})
        t = _tips(plant, ctx, hand)
        np.testing.assert_allclose(t[1] * [-1, 1, 1], t[2], atol=1e-12)
    _set_hand(plant, ctx, hand, {"f1_spread": 0.5, "f2_spread": 0.5})
    t = _tips(plant, ctx, hand)
    assert t[1][0] < -0.05 and t[2][0] > 0.05  # positive spread: F1 to -x, F2 to +x
    _set_hand(plant, ctx, hand, {"f1_spread": math.pi, "f2_spread": math.pi})
    t = _tips(plant, ctx, hand)
    assert t[1][1] > 0.1 and t[2][1] > 0.1  # at pi both beside F3


# ------------------------------------------------------------------------------- sensors


def _collision_names(plant, sg, instance) -> dict[str, set[str]]:
    insp = sg.model_inspector()
    out = {}
    for b in plant.GetBodyIndices(instance):
        body = plant.get_body(b)
        out[body.name()] = {H.geometry_local_name(insp.GetName(g))
                            for g in plant.GetCollisionGeometriesForBody(body)}
    return out


def test_sensor_table_matches_collision_geometry(arm_and_hand):
    plant, sg, wam, hand = arm_and_hand
    names = _collision_names(plant, sg, hand)
    sensed = B.sensed_geometries()
    assert len(B.SENSORS) == 1 + 3 + 3 + 3
    kinds = {s.name: s.kind for s in B.SENSORS}
    assert [kinds[f"f{i}_tip_ft"] for i in B.FINGERS] == ["fingertip_ft"] * 3
    for s in B.SENSORS:
        assert np.linalg.norm(s.n_B) == pytest.approx(1.0)
        for g in s.geometry:
            assert g in names[s.body], (s.name, g)
        if s.kind == "pad":
            assert len(s.geometry) == 1
        else:  # an F/T sensor covers every collision geometry of its fingertip body
            assert set(s.geometry) == names[s.body]
    unsensed = {(b, g) for _, b, g in B.unsensed_geometries()}
    for body, geoms in names.items():
        for g in geoms:
            assert ((body, g) in sensed) != g.startswith("unsensed_"), (body, g)
            assert ((body, g) in sensed) != ((body, g) in unsensed)
    for body, geoms in _collision_names(plant, sg, wam).items():
        assert geoms and all(g.startswith("unsensed_") for g in geoms), body
        assert all((body, g) in unsensed for g in geoms)


def test_sensor_geometry_map(arm_and_hand):
    plant, sg, wam, hand = arm_and_hand
    m = H.sensor_geometry_map(plant, sg, hand)
    assert len(m) == sum(len(s.geometry) for s in B.SENSORS) == 13
    insp = sg.model_inspector()
    for gid, s in m.items():
        assert plant.GetBodyFromFrameId(insp.GetFrameId(gid)).name() == s.body
        assert H.geometry_local_name(insp.GetName(gid)) in s.geometry
        assert insp.GetName(gid).startswith("bhand::")  # Drake scopes names by instance
    all_hand = {g for b in plant.GetBodyIndices(hand)
                for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
    assert set(m) <= all_hand and len(all_hand - set(m)) == len(
        [u for u in B.unsensed_geometries() if u[0] == "bhand"])


def test_pad_centres_lie_on_their_geometry(hand_only):
    """A point 1 mm outside each pad centre along n_B is nearest to that pad's geometry."""
    plant, sg, hand, diagram = hand_only
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    _set_hand(plant, pctx, hand, {"f1_spread": 0.6, "f2_spread": 0.6})
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(ctx))
    m = H.sensor_geometry_map(plant, sg, hand)
    insp = sg.model_inspector()
    for s in B.SENSORS:
        X_WB = plant.GetBodyByName(s.body, hand).EvalPoseInWorld(pctx)
        p = X_WB.multiply(s.p_BC + 0.001 * s.n_B)
        dists = query.ComputeSignedDistanceToPoint(p, threshold=0.01)
        best = min(dists, key=lambda d: d.distance)
        assert best.distance == pytest.approx(0.001, abs=1e-6), s.name
        assert m.get(best.id_G) == s, (s.name, insp.GetName(best.id_G))
        np.testing.assert_allclose(best.grad_W, X_WB.rotation().multiply(s.n_B), atol=1e-6)


def test_hand_self_collisions_filtered(arm_and_hand):
    plant, sg, wam, hand = arm_and_hand
    insp = sg.model_inspector()
    palm = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("bhand_palm", hand))
    tip = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("f1_tip_link", hand))
    link1 = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("wam_link_1", wam))
    link3 = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("wam_link_3", wam))
    assert insp.CollisionFiltered(palm[0], tip[0])
    assert insp.CollisionFiltered(link1[0], link3[0])


# ------------------------------------------------------------------------------- gantry


def test_gantry_pose_exact():
    plant, _ = _plant()
    parser = H.make_parser(plant)
    g = H.add_hand_gantry(plant, parser)
    hand = H.add_bhand(plant, parser)
    H.weld_hand(plant, hand, plant.GetFrameByName("gantry_end", g))
    plant.Finalize()
    assert H.actuated_joint_names(plant, g) == list(B.GANTRY_JOINT_NAMES)
    ctx = plant.CreateDefaultContext()
    for _ in range(5):
        cmd = np.r_[RNG.uniform(-1, 1, 3), RNG.uniform(-3, 3, 3)]
        plant.SetPositions(ctx, g, cmd)
        X = _X(plant, ctx, "bhand_palm", hand)
        np.testing.assert_allclose(X, B.gantry_pose(*cmd), atol=1e-12)
        x, y, z, yaw, pitch, roll = cmd
        X_d = RigidTransform(RollPitchYaw(roll, pitch, yaw), [x, y, z]).GetAsMatrix4()
        np.testing.assert_allclose(X, X_d, atol=1e-12)


# ------------------------------------------------------------------------------- PD gains


def _step_response(which: str, target: dict, T: float, q0=None):
    """Simulate a discrete SAP plant (dt = 2 ms, robot gravity off) with the recommended PD
    gains driving ``which`` to ``target``; return (joint names, t, q, v)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap"), builder)
    parser = H.make_parser(plant)
    if which == "wam":
        inst, gains = H.add_wam(plant, parser=parser), B.WAM_PD_GAINS
        hand = H.add_bhand(plant, parser)
        H.weld_hand(plant, hand, plant.GetFrameByName("wam_hand_mount", inst))
    elif which == "gantry":
        inst, gains = H.add_hand_gantry(plant, parser), B.GANTRY_PD_GAINS
        hand = H.add_bhand(plant, parser)
        H.weld_hand(plant, hand, plant.GetFrameByName("gantry_end", inst))
    else:
        inst = hand = H.add_bhand(plant, parser)
        gains = B.HAND_PD_GAINS
        H.weld_hand(plant, hand, plant.world_frame())
    for i in {inst, hand}:
        plant.set_gravity_enabled(i, False)
    H.set_pd_gains(plant, inst, gains)
    if hand != inst:
        H.set_pd_gains(plant, hand, B.HAND_PD_GAINS)
    plant.Finalize()
    src = builder.AddSystem(ConstantVectorSource(H.desired_state(plant, inst, target)))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(inst))
    if hand != inst:
        hs = builder.AddSystem(ConstantVectorSource(H.desired_state(plant, hand, {})))
        builder.Connect(hs.get_output_port(), plant.get_desired_state_input_port(hand))
    log = LogVectorOutput(plant.get_state_output_port(inst), builder, 0.01)
    sim = Simulator(builder.Build())
    if q0 is not None:
        plant.SetPositions(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), inst, q0)
    sim.AdvanceTo(T)
    data = log.FindLog(sim.get_context())
    n = plant.num_positions(inst)
    order = [plant.GetJointByName(nm, inst).position_start() for nm in H.actuated_joint_names(
        plant, inst)]
    assert order == sorted(order)  # desired-state order == position order for these models
    return H.actuated_joint_names(plant, inst), data.sample_times(), data.data()[:n], \
        data.data()[n:]


def _settle(names, t, q, target, q0):
    """(time after which every moved joint stays beyond 95 % of its step, max overshoot)."""
    qd = np.array([target.get(n, 0.0) for n in names])
    step = qd - np.asarray(q0)
    moved = np.abs(step) > 0
    frac = (q - np.asarray(q0)[:, None])[moved] / step[moved][:, None]
    below = np.flatnonzero(np.any(frac < 0.95, axis=0))
    t95 = t[below[-1] + 1] if len(below) and below[-1] + 1 < len(t) else (
        t[0] if not len(below) else np.inf)
    return t95, frac.max() - 1.0


def test_hand_closes_on_nothing_stably():
    target = {f"f{i}_inner": 2.44 for i in B.FINGERS}
    target |= {f"f{i}_tip": 2.44 * B.TIP_COUPLING_RATIO for i in B.FINGERS}
    target |= {"f1_spread": 0.5, "f2_spread": 0.5}
    names, t, q, v = _step_response("hand", target, 1.5)
    t95, overshoot = _settle(names, t, q, target, np.zeros(8))
    assert t95 < 1.0 and overshoot < 0.01
    # No oscillation: every joint moves monotonically toward its target, and ends at rest.
    sign = np.sign(np.array([target[n] for n in names]))[:, None]
    assert np.all(np.diff(q, axis=1) * sign > -1e-6)
    assert np.abs(v[:, -1]).max() < 0.05
    qd = np.array([target[n] for n in names])
    np.testing.assert_allclose(q[:, -1], qd, atol=2e-3)


def test_wam_and_gantry_gains_converge():
    q0 = B.WAM_HOME_Q
    q1 = q0 + np.array([0.5, 0.5, 0.5, -0.5, 0.5, 0.5, 0.5])
    target = dict(zip(B.WAM_JOINT_NAMES, q1))
    names, t, q, v = _step_response("wam", target, 2.0, q0=q0)
    t95, overshoot = _settle(names, t, q, target, q0)
    assert t95 < 1.0 and overshoot < 0.01
    np.testing.assert_allclose(q[:, -1], q1, atol=1e-3)

    cmd = np.array([0.1, -0.1, 0.1, 0.5, 0.5, 0.5])
    target = dict(zip(B.GANTRY_JOINT_NAMES, cmd))
    names, t, q, v = _step_response("gantry", target, 1.5)
    t95, overshoot = _settle(names, t, q, target, np.zeros(6))
    assert t95 < 0.6 and overshoot < 0.01
    np.testing.assert_allclose(q[:, -1], cmd, atol=1e-4)


def test_arm_and_hand_do_not_touch_at_home_and_zero():
    """Arm-hand pairs are not filtered (separate model instances), so the standard poses must
    be collision-free; shrinking clearances below zero would make the station explode."""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    parser = H.make_parser(plant)
    wam = H.add_wam(plant, parser=parser)
    hand = H.add_bhand(plant, parser)
    H.weld_hand(plant, hand, plant.GetFrameByName("wam_hand_mount", wam))
    plant.Finalize()
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    for q in (B.WAM_HOME_Q, np.zeros(7)):
        plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), wam, q)
        query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(ctx))
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(0.05)
        assert pairs and min(p.distance for p in pairs) > 0.0


def test_collision_geometry_has_friction_and_rigid_hydroelastic(arm_and_hand):
    from pydrake.geometry import Role

    plant, sg, wam, hand = arm_and_hand
    insp = sg.model_inspector()
    for inst, mu in ((hand, B.HAND_FRICTION), (wam, B.ARM_FRICTION)):
        for b in plant.GetBodyIndices(inst):
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(b)):
                props = insp.GetProperties(g, Role.kProximity)
                f = props.GetProperty("material", "coulomb_friction")
                assert (f.static_friction(), f.dynamic_friction()) == (mu, mu)
                # (The compliance type's value class is not bound in pydrake; check presence.)
                assert props.HasProperty("hydroelastic", "compliance_type")
                assert props.GetProperty("hydroelastic", "resolution_hint") == \
                    B.HYDRO_RESOLUTION_HINT
                assert not props.HasProperty("hydroelastic", "hydroelastic_modulus")  # rigid


def test_hydroelastic_contact_on_palm_pad():
    """A compliant box dropped onto the palm (H == world, gravity on for the box only) makes
    hydroelastic contact with the palm pad geometry, identified by sensor_geometry_map."""
    from pydrake.geometry import AddCompliantHydroelasticProperties, Box, ProximityProperties
    from pydrake.multibody.plant import CoulombFriction
    from pydrake.multibody.tree import SpatialInertia

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=0.002, discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback"), builder)
    hand = H.add_bhand(plant)
    H.weld_hand(plant, hand, plant.world_frame())
    plant.set_gravity_enabled(hand, False)
    box = plant.AddRigidBody("box", plant.AddModelInstance("box"), SpatialInertia.SolidBoxWithMass(0.2, 0.04, 0.04, 0.04))
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(0.01, 1e6, props)
    props.AddProperty("material", "coulomb_friction", CoulombFriction(0.8, 0.8))
    plant.RegisterCollisionGeometry(box, RigidTransform(), Box(0.04, 0.04, 0.04), "box", props)
    plant.Finalize()
    sim = Simulator(builder.Build())
    pctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(pctx, box, RigidTransform([0.0, 0.0, B.PALM_SURFACE_Z + 0.021]))
    sim.AdvanceTo(0.3)
    results = plant.get_contact_results_output_port().Eval(pctx)
    m = H.sensor_geometry_map(plant, sg, hand)
    touched = set()
    for i in range(results.num_hydroelastic_contacts()):
        s = results.hydroelastic_contact_info(i).contact_surface()
        touched |= {m[g].name for g in (s.id_M(), s.id_N()) if g in m}
    assert touched == {"palm_pad"}
    assert plant.EvalBodyPoseInWorld(pctx, box).translation()[2] == pytest.approx(
        B.PALM_SURFACE_Z + 0.02, abs=0.003)  # resting on the pad

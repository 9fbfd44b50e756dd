"""Goal sets W_G and the risk rho(tau*(w_hat), b)."""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.belief.grid import HIGH_UNCERTAINTY, LOW_UNCERTAINTY, Belief, PoseGrid, initial_belief
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.procedures import RrgGoal
from wrt_drake.planning.risk import goal_set, in_goal_set, risk
from wrt_drake.task.goal import grasp_error, in_goal_region
from wrt_drake.task.object_goal import goal_grasp_region, goal_wrt


LOPSIDED = (-0.0061, 0.0032, 0.041)   # a goal set's centre off zero: (ex m, ey m, etheta rad)


SHAPED = [((0.0, 0.0, 0.0), "box"), (LOPSIDED, "box"), (LOPSIDED, "diamond"), ((0.0, 0.0, 0.0), "ellipsoid")]


@pytest.mark.parametrize("center, shape", SHAPED)
@pytest.mark.parametrize("name", ["can", "power_drill", "box", "toblerone"])
def test_the_goal_set_is_where_the_grasp_error_is_inside_the_goal_region(name, center, shape):
    """W_G from planar algebra equals the goal-region test applied to X_OH = X_WO(w)^-1 X_WO(w_hat) X_OH*,
    also about a centre off zero and for the ellipsoid and diamond shapes."""
    from dataclasses import replace

    region = replace(goal_grasp_region(load_object(name)), center=center, shape=shape)
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.02, 0.02, 0.2), shape=(11, 11, 9))
    rng = np.random.default_rng(0)
    for w_hat in [(0.0, 0.0, 0.0)] + [tuple(rng.normal(0, [0.01, 0.01, 0.1])) for _ in range(3)]:
        mask = goal_set(grid, w_hat, region)
        X_hand = poses.planar_pose_matrix(*w_hat) @ region.X_OH
        for index in np.ndindex(grid.shape):
            X_OH = poses.invert(poses.planar_pose_matrix(*grid.pose(index))) @ X_hand
            assert mask[index] == in_goal_region(grasp_error(X_OH, region), region), (w_hat, index)


def test_risk_is_the_mass_outside_the_goal_set_and_falls_with_certainty():
    region = goal_grasp_region(load_object("power_drill"))
    wide, narrow = initial_belief((0, 0, 0), HIGH_UNCERTAINTY), initial_belief((0, 0, 0), LOW_UNCERTAINTY)
    assert risk(wide, region) > risk(narrow, region) > 0.0
    point = np.zeros(narrow.grid.shape)
    point[narrow.map_index()] = 1.0
    assert risk(Belief(narrow.grid, point), region) == 0.0
    # Symmetric objects ignore orientation: all the mass at the right place but a wrong angle is still safe.
    can = goal_grasp_region(load_object("can"))
    turned = np.zeros(narrow.grid.shape)
    turned[15, 15, 0] = 1.0
    assert risk(Belief(narrow.grid, turned), can, w_hat=(0.0, 0.0, 0.0)) == 0.0
    assert risk(Belief(narrow.grid, turned), region, w_hat=(0.0, 0.0, 0.0)) == 1.0


@pytest.mark.parametrize("center, shape", SHAPED)
def test_the_symmetric_goal_set_agrees_with_the_judge_far_from_the_estimate(center, shape):
    """For the toblerone the risk's W_G (some w S_k in the plain set) and the judge (the nearest of the three
    goal grasps) agree on poses near w_hat S_k^-1 for every k, w_hat at any heading; each k lets some in."""
    from dataclasses import replace

    region = replace(goal_grasp_region(load_object("toblerone")), center=center, shape=shape)
    rng = np.random.default_rng(1)
    inside_by_turn = [0, 0, 0]
    for _ in range(10):
        w_hat = np.array([*rng.normal(0.0, 0.03, 2), rng.uniform(-np.pi, np.pi)])
        for k, turn in enumerate(region.symmetry_turns()):
            X_WO_k = poses.planar_pose_matrix(*w_hat) @ np.linalg.inv(poses.planar_pose_matrix(*turn))
            W = poses.planar_pose_from_matrix(X_WO_k) + rng.normal(0.0, [0.008, 0.008, 0.08], size=(60, 3))
            mask = in_goal_set(W, w_hat, region)
            X_hand = poses.planar_pose_matrix(*w_hat) @ region.X_OH
            judged = [in_goal_region(grasp_error(poses.invert(poses.planar_pose_matrix(*w)) @ X_hand, region), region)
                      for w in W]
            assert np.array_equal(mask, judged), (w_hat, k)
            inside_by_turn[k] += int(mask.sum())
    assert min(inside_by_turn) > 0, inside_by_turn


def test_a_three_fold_symmetric_object_has_three_goal_grasps():
    """The toblerone turned by 120 deg about its centroid is the same solid: a grasp at the goal turned so is
    a goal grasp and a belief all at w S_1 has no risk for the goal WRT at w; turned about O's origin (off
    the axis) it is not, and without the symmetry neither is."""
    from dataclasses import replace

    region = goal_grasp_region(load_object("toblerone"))
    plain = replace(region, symmetry_order=1)
    (_, _, _), (tx, ty, angle), _ = region.symmetry_turns()
    assert angle == pytest.approx(2 * np.pi / 3) and np.hypot(tx, ty) == pytest.approx(0.0094 * np.sqrt(3), abs=1e-4)
    S = poses.transform(poses.rotation_z(angle), [tx, ty, 0.0])
    about_origin = poses.transform(poses.rotation_z(angle))
    turned = S @ region.X_OH
    assert in_goal_region(grasp_error(turned, region), region)
    assert grasp_error(turned, region).dx == pytest.approx(0.0, abs=1e-9)
    assert not in_goal_region(grasp_error(about_origin @ region.X_OH, region), region)
    assert not in_goal_region(grasp_error(turned, plain), plain)
    # In the belief: the object's pose w, the goal WRT instantiated at w S_1 (a pose 120 deg off).
    w = np.array([0.01, -0.02, 0.3])
    w_hat = poses.planar_pose_from_matrix(poses.planar_pose_matrix(*w) @ np.linalg.inv(
        poses.planar_pose_matrix(tx, ty, angle)))
    grid = PoseGrid.around(w, (0.001, 0.001, 0.005), shape=(5, 5, 5))
    point = np.zeros(grid.shape)
    point[2, 2, 2] = 1.0
    assert risk(Belief(grid, point), region, w_hat=w_hat) == 0.0
    assert risk(Belief(grid, point), plain, w_hat=w_hat) == 1.0
    with pytest.raises(ValueError, match="overlaps its copies 120 deg away"):
        replace(region, theta=np.deg2rad(61.0))


def test_rrg_goal_grasps_when_the_risk_is_low_and_probes_otherwise():
    spec = load_object("power_drill")
    procedure = RrgGoal(goal_wrt(spec), goal_grasp_region(spec), delta=0.1)
    assert not procedure.decide(initial_belief((0, 0, 0), HIGH_UNCERTAINTY), actions_taken=0).final
    forced = procedure.decide(initial_belief((0, 0, 0), HIGH_UNCERTAINTY), actions_taken=9)
    assert forced.final and "forced" in forced.reason
    point = np.zeros((31, 31, 25))
    point[15, 15, 12] = 1.0
    grid = PoseGrid.around((0, 0, 0), LOW_UNCERTAINTY)
    assert procedure.decide(Belief(grid, point), actions_taken=0).final
    with pytest.raises(ValueError, match="risk threshold"):
        RrgGoal(goal_wrt(spec), goal_grasp_region(spec), delta=1.5)


def test_the_grasp_held_is_lifted_in_place_when_its_own_risk_is_below_the_threshold():
    spec = load_object("power_drill")
    region = goal_grasp_region(spec)
    point = np.zeros((31, 31, 25))
    point[15, 15, 12] = 1.0
    belief = Belief(PoseGrid.around((0, 0, 0), LOW_UNCERTAINTY), point)    # the object is at (0, 0, 0)
    lifting = RrgGoal(goal_wrt(spec), region, delta=0.1, lift_held_grasp=True)
    near, far = (0.001, -0.001, 0.002), (0.03, 0.0, 0.0)
    assert risk(belief, region, near) < 0.1 and risk(belief, region, far) == pytest.approx(1.0)
    held = lifting.decide(belief, actions_taken=1, held_at=near)
    assert held.final and held.in_place and np.allclose(held.w_hat, near)
    assert held.risk == pytest.approx(risk(belief, region, near)) and "grasp held" in held.reason
    # A grasp held 3 cm off is let go: the final grasp is made again at the MAP pose.
    regrasp = lifting.decide(belief, actions_taken=1, held_at=far)
    assert regrasp.final and not regrasp.in_place and np.allclose(regrasp.w_hat, belief.map_pose())
    # Without the option the grasp held is ignored.
    plain = RrgGoal(goal_wrt(spec), region, delta=0.1).decide(belief, actions_taken=1, held_at=near)
    assert plain.final and not plain.in_place
    # At the action limit a diffuse belief's forced grasp is the one held when it is no riskier.
    diffuse = initial_belief((0, 0, 0), HIGH_UNCERTAINTY)
    forced = lifting.decide(diffuse, actions_taken=9, held_at=diffuse.map_pose())
    assert forced.final and forced.in_place and "action limit" in forced.reason
    assert not lifting.decide(diffuse, actions_taken=0, held_at=diffuse.map_pose()).final


def test_a_cell_counts_only_with_the_part_of_it_inside_the_goal_set():
    # Cells 1 cm wide and a goal region +-3 mm in x: all the mass in the MAP cell is not a safe grasp, because
    # the object may be anywhere in that cell; about 6/10 of the cell lies inside, so the risk is about 0.4.
    from dataclasses import replace

    region = replace(goal_grasp_region(load_object("power_drill")), x=0.003)
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.05, 0.05, 0.1), shape=(31, 31, 5))
    assert grid.spacing[0] == pytest.approx(0.3 / 31)
    point = np.zeros(grid.shape)
    point[15, 15, 2] = 1.0
    belief = Belief(grid, point)
    assert goal_set(grid, belief.map_pose(), region)[15, 15, 2]        # the centre alone says: inside
    inside = 2 * 0.003 / grid.spacing[0]                               # the exact fraction, x only
    assert risk(belief, region) == pytest.approx(1.0 - inside, abs=0.35 / 5)   # 5 sub-samples per axis
    assert risk(belief, region) > 0.25


def test_the_risk_counts_the_calibrated_goal_set_while_grasps_are_judged_by_the_tolerance():
    from dataclasses import replace
    from pathlib import Path

    from wrt_drake.systems.closed_loop import make_procedure
    from wrt_drake.task.object_goal import goal_offset_region

    drill = load_object("power_drill")
    judged, counted = goal_grasp_region(drill), goal_offset_region(drill)
    offsets = drill.goal_grasp.offset_tolerance
    assert (counted.x, counted.y, counted.theta) == pytest.approx((offsets.x_m, offsets.y_m,
                                                                   np.deg2rad(offsets.theta_deg)))
    c = offsets.center
    assert counted.center == pytest.approx((c.x_m, c.y_m, np.deg2rad(c.theta_deg)))
    assert counted.shape == offsets.shape and judged.shape == "box"
    assert judged.center == (0.0, 0.0, 0.0) and (counted.x, counted.y) != (judged.x, judged.y)
    with pytest.raises(ValueError, match="shape"):
        replace(judged, shape="blob")
    used = make_procedure("rrg-goal", drill, 0.9).region
    assert (used.x, used.y, used.theta, used.center) == (counted.x, counted.y, counted.theta, counted.center)
    # An object without a calibrated goal set counts its tolerance box.
    own = load_object(Path(__file__).resolve().parents[1] / "models/objects/examples/l_block.yaml")
    assert own.goal_grasp.offset_tolerance is None
    assert (goal_offset_region(own).x, goal_offset_region(own).theta) == (goal_grasp_region(own).x, goal_grasp_region(own).theta)


@pytest.mark.parametrize("level", [HIGH_UNCERTAINTY, LOW_UNCERTAINTY])
@pytest.mark.parametrize("center, shape", [(None, None), (LOPSIDED, "box"), (LOPSIDED, "diamond")])
@pytest.mark.parametrize("name", ["power_drill", "cooler", "can", "toblerone"])
def test_the_cell_fractions_skip_no_cell_that_brute_force_would_count(name, center, shape, level):
    """goal_fraction samples only cells near W_G's boundary; sampling every cell must give the same (also
    for a lopsided box and a diamond, and for the toblerone's second goal set 120 deg away)."""
    from dataclasses import replace

    from wrt_drake.planning.risk import CELL_SAMPLES, goal_fraction, in_goal_set
    from wrt_drake.task.object_goal import goal_offset_region

    region = goal_offset_region(load_object(name), "inscribed")     # the set's sampling, not a success map
    if center is not None:
        region = replace(region, center=center, shape=shape)
    grid = initial_belief((0.0, 0.0, 0.0), level).grid     # the coarse grid and the fine (refined) one
    symmetric = name == "toblerone" and level == HIGH_UNCERTAINTY
    w_hat = (0.013, -0.007, 1.0 if symmetric else 0.05)   # 1.0 - 2 pi / 3 is on the high grid too
    W = grid.poses()
    ticks = (np.arange(CELL_SAMPLES) + 0.5) / CELL_SAMPLES - 0.5
    brute = np.mean([in_goal_set(W + np.array([u, v, t]) * grid.spacing, w_hat, region)
                     for u in ticks for v in ticks for t in ticks], axis=0)
    assert np.array_equal(goal_fraction(grid, w_hat, region), brute)
    assert 0.0 < brute.sum()
    if level == LOW_UNCERTAINTY:          # the fine cells: some lie wholly inside (the interior shortcut)
        assert (brute == 1.0).any()
    if symmetric:
        assert brute[W[..., 2] < 0.0].sum() > 0.0 and brute[W[..., 2] > 0.5].sum() > 0.0

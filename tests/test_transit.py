"""Collision-free transits of the WAM (wrt_drake.systems.transit), on real Drake models: the cooler's WRTs,
whose straight joint lines from the start swing the open fingers through the cooler, and a post too tall
to pass over."""

from __future__ import annotations

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.kinematics import Unreachable
from wrt_drake.systems.station import make_kinematics
from wrt_drake.systems.transit import PATH_STEP_RAD, RISE_STEP_M, TRANSIT_MARGIN_M, TransitPlanner
from wrt_drake.task.execution_machine import TransitScene, transit_end_index
from wrt_drake.task.wrt_library import wrt_set

pytestmark = pytest.mark.slow

COOLER_POSE = poses.planar_pose_matrix(0.02, -0.02, 0.0)
FINE_STEP_RAD = 0.005   # finer than the planner's own edge checks (EDGE_STEP_RAD)

POST_YAML = """\
name: post
description: A square post 6 cm across standing 1.4 m tall, higher than the arm can reach over.
mass_kg: 2.0
friction: 0.5
pieces:
  - {kind: box, name: post, size_m: [0.06, 0.06, 1.4], xyz_m: [0, 0, 0.7]}
goal_grasp:
  xyz_m: [0.2, 0, 0.3]
  rpy_deg: [180, 0, 0]
  spread_deg: 0
  approach: {direction: [0, 0, 1], distance_m: 0.05}
  tolerance: {x_m: 0.02, y_m: 0.02, theta_deg: 8}
"""


@pytest.fixture(scope="module")
def cooler_wam():
    spec = load_object("cooler")
    kinematics = make_kinematics(scenario_from_dict({"robot": "wam"}), spec)
    return kinematics, {w.name: w for w in wrt_set(spec, robot="wam")}


def preshape_scene(wrt, X_WO):
    return TransitScene(X_WO, wrt.preshape_command())


def fine_samples(q_path):
    """The path's edges resampled so that no joint moves more than FINE_STEP_RAD between samples."""
    samples = [q_path[0]]
    for a, b in zip(q_path[:-1], q_path[1:]):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / FINE_STEP_RAD)))
        samples += [a + (b - a) * k / n for k in range(1, n + 1)]
    return samples


def test_make_kinematics_attaches_a_planner_only_for_the_wam_with_an_object():
    spec = load_object("cooler")
    assert make_kinematics(scenario_from_dict({"robot": "wam"})).transit_planner is None
    assert isinstance(make_kinematics(scenario_from_dict({"robot": "wam"}), spec).transit_planner, TransitPlanner)
    assert not hasattr(make_kinematics(scenario_from_dict({"robot": "floating"}), spec), "transit_planner")


def test_a_transit_through_the_object_is_replanned_clear_and_ends_at_the_same_configuration(cooler_wam):
    kinematics, wrts = cooler_wam
    planner = kinematics.transit_planner
    wrt = wrts["end_touch_minus_x"]
    scene = preshape_scene(wrt, COOLER_POSE)
    q_first = kinematics.solve_anywhere(wrt.instantiate(COOLER_POSE)[0], kinematics.q_start)
    straight = np.linspace(kinematics.q_start, q_first, 200)
    assert min(planner.clearance(q, scene) for q in straight) < 0.0     # the straight line hits the cooler

    path = planner.transit(kinematics.q_start, q_first, scene)

    assert np.array_equal(path[0], kinematics.q_start) and np.array_equal(path[-1], q_first)
    assert np.max(np.abs(np.diff(path, axis=0))) <= PATH_STEP_RAD + 1e-12
    assert all(planner.is_clear(q, scene) for q in fine_samples(path))
    hand_z = [kinematics.hand_pose(q)[2, 3] for q in path]
    assert max(hand_z) > max(hand_z[0], hand_z[-1]) + 0.05                # it went over the top


def test_the_planner_changes_only_the_transit_not_the_guarded_segments(cooler_wam):
    kinematics, wrts = cooler_wam
    wrt = wrts["end_touch_minus_x"]
    X_WH = wrt.instantiate(COOLER_POSE)
    planned = kinematics.plan(X_WH, kinematics.q_start, scene=preshape_scene(wrt, COOLER_POSE))
    unchecked = kinematics.plan(X_WH, kinematics.q_start)
    guarded_planned = planned[transit_end_index([kinematics.hand_pose(q) for q in planned], X_WH[0]):]
    guarded_unchecked = unchecked[transit_end_index([kinematics.hand_pose(q) for q in unchecked], X_WH[0]):]
    assert len(planned) != len(unchecked)                                  # the transits differ
    assert guarded_planned.shape == guarded_unchecked.shape
    assert np.allclose(guarded_planned, guarded_unchecked, rtol=0.0, atol=1e-9)   # IK seeds equal up to rounding


def test_a_clear_straight_transit_is_returned_unchanged():
    spec = load_object("box")     # low and far from the start pose: the straight line to its top grasp is clear
    kinematics = make_kinematics(scenario_from_dict({"robot": "wam"}), spec)
    wrt = wrt_set(spec, robot="wam")[0]
    scene = preshape_scene(wrt, COOLER_POSE)
    X_WH = wrt.instantiate(COOLER_POSE)
    q_first = kinematics.solve_anywhere(X_WH[0], kinematics.q_start)
    assert all(kinematics.transit_planner.is_clear(q, scene) for q in fine_samples([kinematics.q_start, q_first]))
    assert np.array_equal(kinematics.plan(X_WH, kinematics.q_start, scene=scene),
                          kinematics.plan(X_WH, kinematics.q_start))


def test_a_hand_inside_the_margin_first_rises_straight_up_until_clear(cooler_wam):
    kinematics, wrts = cooler_wam
    planner = kinematics.transit_planner
    wrt = wrts["goal"]
    q_grasp = kinematics.plan(wrt.instantiate(COOLER_POSE), kinematics.q_start)[-1]   # fingers open at the handle
    scene = TransitScene(COOLER_POSE, np.array([wrt.spread, 0.0, 0.0, 0.0]))
    assert not planner.is_clear(q_grasp, scene)

    lead = planner.lead_out(q_grasp, scene)

    assert [planner.is_clear(q, scene) for q in lead] == [False] * (len(lead) - 1) + [True]
    p = np.array([kinematics.hand_pose(q)[:3, 3] for q in lead])
    assert np.allclose(np.diff(p[:, 2]), RISE_STEP_M, atol=2e-3)
    assert np.max(np.abs(p[:, :2] - p[0, :2])) < 2e-3
    back = kinematics.plan(kinematics.hand_pose(kinematics.q_start)[None], q_grasp, scene=scene)
    assert np.array_equal(back[:len(lead)], lead)
    assert np.array_equal(back[-1], kinematics.q_start)     # the start configuration, not another IK solution
    assert all(planner.is_clear(q, scene) for q in fine_samples(back[len(lead) - 1:]))


def test_no_collision_free_transit_is_unreachable_and_says_so(tmp_path):
    (tmp_path / "post.yaml").write_text(POST_YAML)
    kinematics = make_kinematics(scenario_from_dict({"robot": "wam"}), load_object(tmp_path / "post.yaml"))
    planner = kinematics.transit_planner
    scene = TransitScene(poses.planar_pose_matrix(-0.05, 0.1, 0.0), np.zeros(4))
    X_WH = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([0.15, 0.0, 0.3]))   # beyond the post
    q_to = kinematics.solve_anywhere(X_WH, kinematics.q_start)
    assert planner.is_clear(kinematics.q_start, scene) and planner.is_clear(q_to, scene)
    assert not planner.is_edge_clear(kinematics.q_start, q_to, scene)

    with pytest.raises(Unreachable, match="waypoint 0: no collision-free transit was found") as error:
        kinematics.plan(X_WH[None], kinematics.q_start, scene=scene)
    assert f"within {TRANSIT_MARGIN_M * 100:.0f} cm of the object or the table" in str(error.value)
    assert np.allclose(kinematics.plan(X_WH[None], kinematics.q_start)[-1], q_to)   # unchecked, it would go


def test_the_floating_hand_ignores_the_scene():
    kinematics = make_kinematics(scenario_from_dict({"robot": "floating"}))
    spec = load_object("cooler")
    wrt = {w.name: w for w in wrt_set(spec)}["goal"]
    X_WH = wrt.instantiate(COOLER_POSE)
    assert np.array_equal(kinematics.plan(X_WH, kinematics.q_start, scene=preshape_scene(wrt, COOLER_POSE)),
                          kinematics.plan(X_WH, kinematics.q_start))

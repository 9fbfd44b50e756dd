"""The goal regions are sound: a grasp that ends inside an object's goal region holds the object when lifted.

For every object and both robots the goal WRT is run with the object displaced from its estimate by 0.8 of
each half-width of its goal region, one axis at a time (x, y, and theta for objects that are not
rotationally symmetric). Every run that ends inside the region must lift the object (the paper: "the goal
region for each object was hand-chosen to guarantee that being within the goal region ensures a stable
grasp"). The region must also not be empty of successes: offsets of half the x and y half-widths succeed.
(The regions were chosen by also checking +-1.0 of each half-width with both robots.)
"""

import pytest

from wrt_drake.objects.spec import list_objects, load_object
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import execute_wrt

pytestmark = pytest.mark.slow

ROBOTS = ("floating", "wam")
HALF_WIDTH_SIGN = {"floating": (1.0,), "wam": (-1.0,)}


def _offsets(name: str, fraction: float, with_theta: bool, signs=(1.0, -1.0)):
    spec = load_object(name)
    tol = spec.goal_grasp.tolerance
    offsets = [(s * fraction * tol.x_m, 0.0, 0.0) for s in signs] + [(0.0, s * fraction * tol.y_m, 0.0) for s in signs]
    if with_theta and not spec.rotational_symmetry:
        offsets += [(0.0, 0.0, s * fraction * tol.theta_deg) for s in signs]
    return offsets


def _run(robot: str, name: str, offset):
    scenario = scenario_from_dict({"robot": robot, "object": name,
                                   "true_pose": {"x_m": offset[0], "y_m": offset[1], "theta_deg": offset[2]}})
    return execute_wrt(scenario, lift=True)


def _describe(run) -> str:
    e = run.grasp_error
    error = "none" if e is None else f"dx={e.dx * 1e3:+.1f} mm dy={e.dy * 1e3:+.1f} mm dtheta={e.dtheta:+.3f} rad"
    return f"status={run.status} in_region={run.in_goal_region} lifted={run.lifted} {error} {run.message}"


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", list_objects())
def test_inside_the_goal_region_means_held_when_lifted(robot, name):
    """At +-0.8 of each half-width every run that ends in the region is lifted."""
    failures = []
    for offset in _offsets(name, 0.8, with_theta=True):
        run = _run(robot, name, offset)
        assert run.status == "done", f"offset {offset}: {_describe(run)}"
        if run.in_goal_region and not run.lifted:
            failures.append(f"offset {offset}: {_describe(run)}")
    assert not failures, "ended in the goal region but dropped when lifted:\n" + "\n".join(failures)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", list_objects())
def test_half_width_offsets_succeed(robot, name):
    """At 0.5 of the x and y half-widths the grasp ends in the region and lifts the object. To keep the
    suite short each robot takes one sign (floating +, WAM -), so both signs of each axis are covered."""
    failures = [f"offset {offset}: {_describe(run)}"
                for offset in _offsets(name, 0.5, with_theta=False, signs=HALF_WIDTH_SIGN[robot])
                for run in [_run(robot, name, offset)] if not run.success]
    assert not failures, "offsets inside the region did not succeed:\n" + "\n".join(failures)


@pytest.mark.parametrize("name", ["power_drill", "box"])
def test_the_calibrated_goal_set_holds_at_its_check_points(name):
    """``W_G`` (the YAML's ``offset_tolerance``: half-widths about a centre, and a shape) is what the risk
    counts as success: on the floating hand the goal WRT succeeds with the grasp displaced to 0.9 of each of
    its check points (vertices, edge and diagonal points), and fails well outside it (at 2.5 times its
    x half-width), so the region is neither optimistic nor trivially small."""
    import numpy as np

    from wrt_drake.app.calibrate_cmd import grasp_oracle
    from wrt_drake.task.goal_calibration import check_points

    spec = load_object(name)
    box = spec.goal_grasp.offset_tolerance
    half = np.array([box.x_m, box.y_m, np.deg2rad(box.theta_deg)])
    center = np.array([box.center.x_m, box.center.y_m, np.deg2rad(box.center.theta_deg)])
    succeeds = grasp_oracle(scenario_from_dict({"robot": "floating", "object": name}))
    failed = [e for e in check_points(center, 0.9 * half, box.shape, spec.rotational_symmetry) if not succeeds(e)]
    assert not failed, f"check points of W_G that fail: {failed}"
    assert not all(succeeds(center + s * np.array([2.5 * half[0], 0.0, 0.0])) for s in (-1.0, 1.0))


@pytest.mark.parametrize("name, theta_deg", [("power_drill", 60.0), ("power_drill", -80.0), ("spray_bottle", 80.0)])
def test_the_goal_grasp_holds_an_object_turned_far_from_the_start_when_its_pose_is_known(name, theta_deg):
    """With the pose known, the goal grasp succeeds whichever way the object faces: the transit turns the
    hand above the first waypoint (these turns once swept the open fingers into the object)."""
    pose = {"x_m": 0.02, "y_m": -0.03, "theta_deg": theta_deg}
    run = execute_wrt(scenario_from_dict({"robot": "floating", "object": name, "true_pose": pose,
                                          "nominal_pose": pose}), lift=True)
    assert run.success, _describe(run)


@pytest.mark.parametrize("k", [1, 2])
def test_the_toblerone_turned_by_a_third_about_its_axis_is_grasped_as_at_home(k):
    """The triangle's symmetry is real in the simulation: the object turned by 120 k deg about its centroid,
    the goal WRT run at the untouched estimate, lifts it with the grasp error measured from the nearest of
    its three goal grasps as small as at home (the grasp lands 120 k deg from the goal as authored)."""
    import numpy as np

    from wrt_drake import poses
    from wrt_drake.task.object_goal import goal_grasp_region

    region = goal_grasp_region(load_object("toblerone"))
    tx, ty, angle = region.symmetry_turns()[k]
    # The estimate X_WO = I (the nominal pose), the object at X_WO S_k.
    true_pose = {"x_m": tx, "y_m": ty, "theta_deg": float(np.rad2deg(poses.wrap_angle(angle)))}
    run = execute_wrt(scenario_from_dict({"robot": "floating", "object": "toblerone", "true_pose": true_pose}),
                      lift=True)
    assert run.success, _describe(run)
    home = _run("floating", "toblerone", (0.0, 0.0, 0.0))
    assert home.success, _describe(home)
    e, e0 = run.grasp_error, home.grasp_error
    assert abs(e.dtheta - e0.dtheta) < np.deg2rad(2.0) and np.hypot(e.dx - e0.dx, e.dy - e0.dy) < 0.003

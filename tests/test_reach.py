"""Reachability of the WRTs on the WAM at its default mount (issue 15 items 1-2) and ``wrt-drake reach``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from wrt_drake import poses
from wrt_drake.cli import main
from wrt_drake.objects.spec import list_objects, load_object
from wrt_drake.scenario import Scenario
from wrt_drake.systems.reachability import (axis_quadrature, checkpoints, executable, prior_quadrature,
                                            reach_report, reachable)
from wrt_drake.systems.station import make_kinematics
from wrt_drake.task.wrt import GOAL, INFO, WorldRelativeTrajectory
from wrt_drake.task.wrt_library import wrt_set

#: The quadrature the reach goals are judged on (cells per axis over +-3 sigma).
POINTS = (3, 3, 5)
#: Issue 15's goal: the goal WRT reachable over this fraction of the high prior's mass (the pitcher excepted).
GOAL_MASS = 0.99
#: Goal WRTs still short of GOAL_MASS at the default mount, with the mass they do reach (measured 98.8 % each
#: with their WAM approaches; 97.8 %, 98.2 % and 97.4 % before). The cell 10 cm nearer the base and 10 cm toward
#: it in y, turned 0 (1.1 % of the mass), is out of reach for all three: the arm reaches their grasps there but
#: no hand pose behind them farther than 4 to 6 cm back (Drake's IK from 60 random seeds), none of them 5 cm
#: clear of the object, where a transit must end (the can's grasp, 3.7 cm nearer the object's centre than the
#: giant tea cup's, is reached there from above). The far cell 10 cm away in x and y turned -72 deg (0.1 %) is
#: out of reach as well.
GOAL_SHORT = {"giant_tea_cup": 0.985, "spray_bottle": 0.985, "power_drill": 0.985}
#: The floating hand's WRT sets of the objects given WAM-only touches (its campaign records must stay
#: reproducible): as they were before those touches.
FLOATING_SETS = {
    "cup": ["goal", "side_touch_minus_y", "side_touch_plus_y"],
    "spray_bottle": ["goal", "side_touch_minus_y", "side_touch_plus_y", "front_touch_plus_x"],
    "toblerone": ["goal", "slant_touch_minus_x", "slant_touch_plus_x", "flat_touch_plus_y"],
}


def test_axis_quadrature_gives_each_cell_its_gaussian_mass():
    centres, mass = axis_quadrature(sigma=0.05, num_sigma=3.0, points=6)
    edges = np.linspace(-0.15, 0.15, 7)
    expected = np.diff(stats.norm.cdf(edges, scale=0.05))
    np.testing.assert_allclose(mass, expected / expected.sum(), rtol=1e-12)
    np.testing.assert_allclose(centres, (edges[1:] + edges[:-1]) / 2, atol=1e-15)


def test_prior_quadrature_is_centred_on_the_nominal_pose_and_caps_theta_at_the_circle():
    xyt, weights = prior_quadrature(np.array([0.1, -0.2, 0.3]), (0.05, 0.05, np.deg2rad(30.0)), 3.0, (3, 3, 5))
    assert xyt.shape == (45, 3) and weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(np.sum(weights[:, None] * xyt, axis=0), [0.1, -0.2, 0.3], atol=1e-12)
    wide, _ = prior_quadrature(np.zeros(3), (0.01, 0.01, np.deg2rad(90.0)), 3.0, (1, 1, 4))
    assert np.max(np.abs(wide[:, 2])) < np.pi      # +-3 sigma = +-270 deg is cut to the circle


def test_goal_checkpoints_add_the_lift_and_information_ones_do_not():
    spec = load_object("can")
    goal, info = wrt_set(spec, robot="wam")[0], wrt_set(spec, robot="wam")[1]
    X_WO = poses.planar_pose_matrix(0.02, -0.01, 0.4)
    goal_points = checkpoints(goal, X_WO, lift_height_m=0.1)
    assert len(goal_points) == len(goal.X_OH) + 1
    np.testing.assert_allclose(goal_points[-1][:3, 3], goal_points[-2][:3, 3] + [0, 0, 0.1], atol=1e-12)
    assert len(checkpoints(info, X_WO, 0.1)) == len(info.X_OH)


def test_a_hand_pose_beyond_the_arm_is_not_reachable_and_the_start_pose_is():
    kinematics = make_kinematics(Scenario(robot="wam"))
    X_start = kinematics.hand_pose(kinematics.q_start)
    assert reachable(kinematics, X_start[None])
    far = X_start.copy()
    far[:3, 3] += [1.5, 0.0, 0.0]
    assert not reachable(kinematics, np.stack([X_start, far]))


def test_the_floating_hand_reaches_every_wrt_everywhere():
    scenario = Scenario(robot="floating", object="power_drill")
    rows = reach_report(make_kinematics(scenario), wrt_set(load_object("power_drill")), np.zeros(3),
                        {"high": scenario.belief.sigma("high")}, 3.0, 0.1, points=(2, 2, 3))
    assert [row.mass["high"] for row in rows] == pytest.approx([1.0] * len(rows))


@pytest.mark.parametrize("name", sorted(FLOATING_SETS))
def test_the_wam_only_touches_leave_the_floating_hands_set_as_it_was(name):
    """The WAM-only replacements (``robots: [wam]``) are not in the floating hand's set, and the touches they
    replace on the WAM (``robots: [floating]``) still are; the WAM's set has no far-side touch."""
    spec = load_object(name)
    assert [w.name for w in wrt_set(spec, robot="floating")] == FLOATING_SETS[name]
    wam = [w.name for w in wrt_set(spec, robot="wam")]
    assert [n for n in wam if n.startswith("wam_")] and not set(wam) & {"front_touch_plus_x", "slant_touch_plus_x"}


@pytest.mark.slow
@pytest.mark.parametrize("name", list_objects())
def test_the_wam_reaches_the_goal_and_two_information_wrts(name):
    """At the default mount, over the high-uncertainty prior (5 cm, 30 deg; quadrature POINTS): at least two
    information WRTs over >= 95 % of the mass, and the goal WRT over >= 99 % (less
    for GOAL_SHORT; the pitcher excepted: its handle turned away is what re-orientation is for). The side grasps reach it with their
    WAM-only approaches (``goal_grasp.wam_approach``: e.g. the can's straight down to 3 cm back and 3 cm up,
    then 45 deg to the grasp), the cooler with the base 2 cm above the table top (its lift at the far cells).
    The spray bottle's second and the cup's two informative WRTs are WAM-only touches from the robot's side of
    the table (``robots: [wam]``), the toblerone's second a WAM-only fingertip probe of its slanted face toward
    the arm (the palm touch of that face, slant_touch_minus_x, reaches 81 %: the turn +36 deg is out of the
    wrist's reach, and with the hand turned about its approach no palm-first touch of the face reaches the
    prism 10 cm nearer the base, turned 0)."""
    scenario = Scenario(robot="wam", object=name)
    rows = reach_report(make_kinematics(scenario), wrt_set(load_object(name), robot="wam"), np.zeros(3),
                        {"high": scenario.belief.sigma("high")}, 3.0, scenario.execution.lift_height_m,
                        points=POINTS)
    mass = {row.name: row.mass["high"] for row in rows}
    goal = next(row for row in rows if row.kind == GOAL)
    informative = [row.name for row in rows if row.kind == INFO and row.mass["high"] >= 0.95]
    if name == "brita_pitcher":
        assert 0.5 < goal.mass["high"] < 0.99, mass
    else:
        assert goal.mass["high"] >= GOAL_SHORT.get(name, GOAL_MASS), mass
    assert len(informative) >= 2, mass


@pytest.mark.slow
@pytest.mark.parametrize("name", ["can", "cup", "tea_box"])
def test_the_wams_side_grasps_run_clear_of_the_object_over_99_percent(name):
    """Executable, not only reachable: the whole goal WRT planned as the executor plans it, its transit 5 cm
    clear of the table and the object (the WAM's approach from above still leaves the open fingers clear of
    it)."""
    scenario = Scenario(robot="wam", object=name)
    spec = load_object(name)
    (row,) = reach_report(make_kinematics(scenario, spec), wrt_set(spec, robot="wam")[:1], np.zeros(3),
                          {"high": scenario.belief.sigma("high")}, 3.0, scenario.execution.lift_height_m,
                          points=POINTS, check_execution=True)
    assert row.executable_mass["high"] >= GOAL_MASS, row


def test_an_executable_wrt_is_a_reachable_one_whose_transit_is_clear():
    """The spray bottle's goal with a stand-off only 3 cm back and 15 cm up is reachable, but there its transit
    cannot end 5 cm clear of the bottle's top; from its own WAM approach (3 cm back and 18 cm up, down to 3 cm
    up, then 45 deg to the grasp) it is both."""
    scenario = Scenario(robot="wam", object="spray_bottle")
    spec = load_object("spray_bottle")
    kinematics = make_kinematics(scenario, spec)
    goal = wrt_set(spec, robot="wam")[0]
    X_grasp = goal.X_OH[-1]
    too_close = X_grasp.copy()
    too_close[:3, 3] += [-0.03, 0.0, 0.15]
    steep = WorldRelativeTrajectory(name="goal", kind=GOAL, X_OH=np.stack([too_close, X_grasp]))
    X_WO = np.eye(4)
    lift = scenario.execution.lift_height_m
    assert reachable(kinematics, checkpoints(steep, X_WO, lift))
    assert not executable(kinematics, steep, X_WO, lift)
    assert executable(kinematics, goal, X_WO, lift)


def test_reach_command_reports_json_and_fails_when_a_goal_is_short(capsys):
    status = main(["reach", "--object", "brita_pitcher", "--levels", "high", "--points", "2", "2", "3", "--json",
                   "--no-progress"])
    report = json.loads(capsys.readouterr().out)
    (pitcher,) = report["reports"]
    assert pitcher["object"] == "brita_pitcher" and pitcher["robot"] == "wam"
    names = [row["name"] for row in pitcher["wrts"]]
    assert names[0] == "goal" and set(names) == {w.name for w in wrt_set(load_object("brita_pitcher"), robot="wam")}
    goal_mass = pitcher["wrts"][0]["mass"]["high"]
    assert (status == 1) == (goal_mass < 0.99) and report["goal_short"] == (["brita_pitcher"] if status else [])


def test_reach_command_names_an_unknown_object(capsys):
    assert main(["reach", "--object", "teapot", "--no-progress"]) == 2
    assert "teapot" in capsys.readouterr().err


def test_reach_command_refuses_a_mount_that_cannot_reach_the_start_pose(capsys):
    assert main(["reach", "--object", "can", "--wam-base", "2.5", "0", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the start pose" in err and "--wam-base" in err and "Traceback" not in err


def test_reach_command_reports_the_executable_fraction_when_asked(capsys):
    argv = ["reach", "--object", "spray_bottle", "--levels", "high", "--points", "1", "1", "3", "--json",
            "--no-progress"]
    main(argv)
    plain = json.loads(capsys.readouterr().out)["reports"][0]["wrts"]
    assert all(row["executable_mass"] is None for row in plain)
    main(argv + ["--executable"])
    rows = json.loads(capsys.readouterr().out)["reports"][0]["wrts"]
    assert [row["mass"] for row in rows] == [row["mass"] for row in plain]
    assert all(0.0 <= row["executable_mass"]["high"] <= row["mass"]["high"] for row in rows)
    assert rows[0]["executable_mass"]["high"] == pytest.approx(1.0)     # the goal at the nominal turns

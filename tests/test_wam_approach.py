"""The WAM's own goal approach (``goal_grasp.wam_approach``): a short approach entered from straight above, which
the arm reaches where the floating hand's stand-off is not, used on the WAM only, so the floating hand's goal WRTs (and its recorded campaigns) are untouched; and, in physics, the
WAM's goal grasp of every object that has one still holds the object through the lift.
"""

import numpy as np
import pytest
import yaml

from wrt_drake.objects.spec import ObjectSpecError, list_objects, load_object, parse_object
from wrt_drake.task.object_goal import goal_wrt
from wam_goal_grasp import run_wam_goal_grasp

#: The objects whose goal grasp has a WAM-only approach (models/objects/*.yaml ``wam_approach``), and each
#: WAM goal WRT's waypoints minus the grasp's position, in O (m): the can's, cup's and tea box's straight down
#: from 15 cm up to 3 cm back and 3 cm up, then the floating hand's 45 deg line; the giant tea cup's from 14.2
#: cm up to 4.2 cm back and up; the spray bottle's from 18 cm up (over its head) to 3 cm back and up; the
#: drill's level, from 12 cm back (16 cm on the floating hand).
WAM_OFFSETS = {
    "can": [[-0.03, 0.0, 0.15], [-0.03, 0.0, 0.03], [0.0, 0.0, 0.0]],
    "cup": [[-0.03, 0.0, 0.15], [-0.03, 0.0, 0.03], [0.0, 0.0, 0.0]],
    "giant_tea_cup": [[-0.0424, 0.0, 0.1424], [-0.0424, 0.0, 0.0424], [0.0, 0.0, 0.0]],
    "power_drill": [[-0.12, 0.0, 0.0], [0.0, 0.0, 0.0]],
    "spray_bottle": [[-0.03, 0.0, 0.18], [-0.03, 0.0, 0.03], [0.0, 0.0, 0.0]],
    "tea_box": [[-0.03, 0.0, 0.15], [-0.03, 0.0, 0.03], [0.0, 0.0, 0.0]],
}
WAM_APPROACH = tuple(WAM_OFFSETS)
#: The floating hand's goal WRT offsets: 0.15 m along H (1, 0, 1) / sqrt 2 (10.6 cm back and up), the drill's
#: 0.16 m level.
D45 = 0.15 / np.sqrt(2)
FLOATING_OFFSETS = {name: [[-D45, 0.0, D45], [0.0, 0.0, 0.0]] for name in WAM_OFFSETS} | {
    "power_drill": [[-0.16, 0.0, 0.0], [0.0, 0.0, 0.0]]}


def _offsets_O(spec, robot: str) -> np.ndarray:
    """Each waypoint's position minus the grasp's, in the object frame (m), of ``robot``'s goal WRT."""
    wrt = goal_wrt(spec, robot)
    return wrt.X_OH[:, :3, 3] - wrt.X_OH[-1][:3, 3]


def test_the_objects_with_a_wam_approach_are_the_ones_listed():
    assert tuple(n for n in list_objects() if load_object(n).goal_grasp.wam_approach is not None) == WAM_APPROACH


@pytest.mark.parametrize("name", WAM_APPROACH)
def test_the_wam_comes_down_behind_the_grasp_and_the_floating_hand_approaches_as_before(name):
    spec = load_object(name)
    np.testing.assert_allclose(_offsets_O(spec, "floating"), FLOATING_OFFSETS[name], atol=1e-12)
    np.testing.assert_allclose(_offsets_O(spec, "wam"), WAM_OFFSETS[name], atol=2e-4)
    # the grasp itself and the hand's orientation are the same on both robots
    wam, floating = goal_wrt(spec, "wam").X_OH, goal_wrt(spec, "floating").X_OH
    np.testing.assert_array_equal(wam[-1], floating[-1])
    for X in wam:
        np.testing.assert_array_equal(X[:3, :3], floating[0][:3, :3])


def test_without_a_wam_approach_both_robots_share_the_approach():
    spec = load_object("box")
    assert spec.goal_grasp.wam_approach is None
    np.testing.assert_array_equal(goal_wrt(spec, "wam").X_OH, goal_wrt(spec, "floating").X_OH)


def _can_data(**wam_approach):
    data = yaml.safe_load(load_object("can").source.read_text())
    data["goal_grasp"]["wam_approach"] = wam_approach
    return data


def test_a_wam_approach_is_checked_like_the_approach(tmp_path):
    spec = parse_object(_can_data(direction=[0, 0, 2], distance_m=0.2), tmp_path / "can.yaml")
    assert spec.goal_grasp.wam_approach.direction == (0.0, 0.0, 1.0)      # normalised
    np.testing.assert_allclose(_offsets_O(spec, "wam"), [[-0.2, 0.0, 0.0], [0.0, 0.0, 0.0]], atol=1e-12)
    with pytest.raises(ObjectSpecError, match=r"goal_grasp\.wam_approach\.rise_m"):
        parse_object(_can_data(direction=[1, 0, 1], rise_m=-0.05), tmp_path / "can.yaml")
    with pytest.raises(ObjectSpecError, match=r"goal_grasp\.wam_approach\.distance_m"):
        parse_object(_can_data(direction=[1, 0, 1], distance_m=-0.1), tmp_path / "can.yaml")
    with pytest.raises(ObjectSpecError, match=r"goal_grasp\.wam_approach\.direction"):
        parse_object(_can_data(direction=[0, 0, 0], distance_m=0.1), tmp_path / "can.yaml")
    with pytest.raises(ObjectSpecError, match=r"goal_grasp\.wam_approach\.speed"):
        parse_object(_can_data(direction=[1, 0, 1], speed=0.1), tmp_path / "can.yaml")


@pytest.mark.slow
@pytest.mark.parametrize("name", WAM_APPROACH)
@pytest.mark.parametrize("true_pose, assumed_offset", [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),           # the goal WRT at the true pose
    ((0.03, -0.02, 10.0), (0.005, -0.003, -3.0)),  # ... instantiated 5 mm, 3 mm and 3 deg off it
    ((0.0, 0.0, 0.0), (0.008, 0.0, 0.0)),          # the object 8 mm nearer the robot than assumed (a steep
], ids=["at-true-pose", "small-offset", "nearer"])  # stand-off's palm came down on its top edge there)
def test_the_wams_goal_grasp_from_its_own_approach_holds_through_the_lift(name, true_pose, assumed_offset):
    scenario, runner, run = run_wam_goal_grasp(name, true_pose, assumed_offset)

    assert run.status == "done", run.message
    assert run.in_goal_region, run.grasp_error
    assert run.X_WO_after[2, 3] - run.X_WO_before[2, 3] > 0.5 * scenario.execution.lift_height_m
    assert run.lifted

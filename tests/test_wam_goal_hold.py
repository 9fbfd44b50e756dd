"""The WAM's goal grasp of the cooler holds the cooler through the lift, in physics.

The cooler's only graspable part is a 24 mm bar 75 mm above its lid. The goal grasp closes the fingers past the
bar and under it; at the floating hand's grasp pose the fingertips' lowest point passes within a fraction of a
millimetre of the lid. The WAM places the hand only to about 2 mm (its joints overshoot the end of the approach),
and at that pose two or three fingertips stopped on the lid and the arm lifted the empty hand ("not held when
lifted", with the belief right). The WAM's goal grasp stops short of it along the palm normal (the goal grasp's
``wam_backoff_m``).

Each physics case runs the WAM's goal WRT once, on the cooler where the grasp failed before: at the true pose,
and instantiated a few millimetres and degrees off it (inside the calibrated offset region ``W_G``).
"""

import numpy as np
import pytest

from wrt_drake.robot import barrett, hand_layout
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.kinematics import GantryKinematics
from wrt_drake.systems.station import build_station
from wrt_drake.task.object_goal import goal_wrt
from wam_goal_grasp import run_wam_goal_grasp

#: The WAM's hand ends the approach up to ~2 mm past the commanded pose along it; the fingertips' sweep must
#: clear the lid by at least this much on the WAM.
WAM_PLACEMENT_M = 0.002
#: The cooler must stay this upright while it hangs from the bar.
HELD_TILT_RAD = np.deg2rad(10.0)


def _finger_lid_clearance(robot: str) -> float:
    """The least signed distance (m) between any finger geometry and the lid while the fingers close from open
    to fully closed (inner joints 0 to INNER_MAX, tips coupled), the hand held exactly at ``robot``'s goal grasp
    of the cooler standing at the origin. The hand is placed by the gantry, whose joints give any pose exactly."""
    station = build_station(scenario_from_dict({"robot": "floating", "object": "cooler"}))
    plant = station.plant
    context = plant.GetMyMutableContextFromRoot(station.diagram.CreateDefaultContext())
    X_WH = goal_wrt(station.object_spec, robot).instantiate(np.eye(4))[-1]
    for name, value in zip(barrett.GANTRY_JOINT_NAMES, GantryKinematics.from_hand_pose(X_WH)):
        joint = plant.GetJointByName(name, station.arm_instance)
        joint.set_translation(context, value) if name[-1] in "xyz" else joint.set_angle(context, value)
    inspector = station.scene_graph.model_inspector()
    closest = np.inf
    for inner in np.linspace(0.0, hand_layout.INNER_MAX, 97):
        command = np.array([0.0, inner, inner, inner])
        for name, value in zip(hand_layout.JOINT_NAMES, hand_layout.expand_command(command)):
            plant.GetJointByName(name, station.hand_instance).set_angle(context, value)
        query = plant.get_geometry_query_input_port().Eval(context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.05):
            names = {inspector.GetName(pair.id_A).split("::")[-1], inspector.GetName(pair.id_B).split("::")[-1]}
            if any(n.endswith("_lid") for n in names) and any(n.startswith("f") for n in names):
                closest = min(closest, pair.distance)
    return closest


def test_the_wams_cooler_grasp_closes_clear_of_the_lid_where_the_floating_hands_grazes_it():
    floating, wam = _finger_lid_clearance("floating"), _finger_lid_clearance("wam")
    assert floating < 0.5e-3                      # the fingertips all but touch the lid at the gantry's grasp
    assert wam > WAM_PLACEMENT_M                  # ... and clear it by more than the WAM's placement error


@pytest.mark.slow
@pytest.mark.parametrize("true_pose, assumed_offset", [
    ((0.05, 0.0, 0.0), (0.0, 0.0, 0.0)),          # the goal WRT at the true pose
    ((0.0, 0.0, 30.0), (0.005, -0.003, -3.0)),    # ... instantiated 5 mm, 3 mm and 3 deg off it
], ids=["at-true-pose", "small-offset"])
def test_the_wams_cooler_goal_grasp_holds_the_cooler_through_the_lift(true_pose, assumed_offset):
    scenario, runner, run = run_wam_goal_grasp("cooler", true_pose, assumed_offset)

    assert run.status == "done", run.message
    assert run.in_goal_region, run.grasp_error
    rise = run.X_WO_after[2, 3] - run.X_WO_before[2, 3]
    assert rise > 0.5 * scenario.execution.lift_height_m     # the cooler came up with the hand ...
    assert run.lifted                                        # ... and stayed in it through the hold
    tilt = np.arccos(np.clip(run.X_WO_after[2, 2], -1.0, 1.0))
    assert tilt < HELD_TILT_RAD                              # hanging level from the bar, not from one finger
    fingers = {name[:2] for name in run.touch.lifting[-1][1]}    # what still feels the bar at the hold's end:
    assert "f3" in fingers and fingers & {"f1", "f2"}, fingers  # the thumb and a finger across the bar from it

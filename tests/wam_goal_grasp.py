"""One WAM goal grasp in physics, the object at a true pose and the goal WRT instantiated at an offset from it
(shared by the goal-grasp tests of tests/test_wam_approach.py and tests/test_wam_goal_hold.py)."""

import numpy as np

from wrt_drake import poses
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner


def run_wam_goal_grasp(object_name: str, true_pose, assumed_offset):
    """The scenario and the run of the goal WRT with its lift: the object at ``true_pose`` (x m, y m, theta deg),
    the WRT at ``true_pose + assumed_offset``; also the runner, for what the test reads after the run."""
    x, y, theta_deg = true_pose
    scenario = scenario_from_dict({"robot": "wam", "object": object_name,
                                   "true_pose": {"x_m": x, "y_m": y, "theta_deg": theta_deg}})
    runner = StationRunner(scenario)
    dx, dy, dtheta_deg = assumed_offset
    X_WO_assumed = poses.planar_pose_matrix(x + dx, y + dy, np.deg2rad(theta_deg + dtheta_deg))
    return scenario, runner, runner.execute(runner.station.goal_wrt(), X_WO_assumed, lift=True)

"""The estimator fed by the Drake station: probes of the box at a known offset localise it."""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.wrt import INFO, WorldRelativeTrajectory

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("belief_station")]

TRUE_OFFSET = (0.012, -0.009, np.deg2rad(4.0))
PRIOR_SIGMA = (0.03, 0.03, np.deg2rad(10.0))


def _end_touch_wrt(box_half_length: float, height: float):
    """Turn the hand high above the table, descend behind the box's -x end, then approach the end face along
    +x until the hand touches it: it measures x."""
    R = poses.rotation_rpy(0.0, np.pi / 2, 0.0)
    target = np.array([-box_half_length - 0.06, 0.0, height])
    waypoints = [poses.transform(R, target + offset) for offset in ([-0.12, 0.0, 0.30], [-0.12, 0.0, 0.0], [0.0, 0.0, 0.0])]
    return WorldRelativeTrajectory("touch_end", INFO, np.stack(waypoints))


@pytest.fixture(scope="module")
def box_probes():
    scenario = scenario_from_dict({"robot": "floating", "object": "box", "seed": 5,
                                   "true_pose": {"x_m": TRUE_OFFSET[0], "y_m": TRUE_OFFSET[1],
                                                 "theta_deg": float(np.rad2deg(TRUE_OFFSET[2]))}})
    runner = StationRunner(scenario)
    geometry = runner.station.object_geometry
    estimator = StateEstimator.for_object(geometry)
    grid = PoseGrid.around((0.0, 0.0, 0.0), PRIOR_SIGMA)
    belief = Belief.gaussian(grid, PRIOR_SIGMA)
    lo, hi = geometry.bounds
    probes = [runner.station.goal_wrt(), _end_touch_wrt(-lo[0], 0.055)]   # the palm clears the table
    history = []
    for step in range(6):   # a handful: three goal probes and three end touches
        wrt = probes[step % 2]
        run = runner.execute(wrt, belief.X_WO_map(), lift=False)
        assert run.status == "done", run.message
        belief, info = estimator.update(belief, run.observation)
        history.append((wrt.name, belief.map_pose(), poses.planar_pose_from_matrix(run.X_WO_after), info))
    return belief, history


def test_probes_bring_the_map_pose_near_the_truth(box_probes):
    belief, history = box_probes
    _, map_pose, true_pose, _ = history[-1]
    cells = belief.grid.cell_distance(map_pose, true_pose)
    # x and y within one cell; theta within one and a half (2.4 deg cells): the probes turn the box by a few
    # degrees each, and goal probes and end touches say little about theta.
    assert np.all(cells <= np.array([1.0, 1.0, 1.5]) + 1e-9), f"MAP {map_pose} vs truth {true_pose}: {cells} cells"


def test_uncertainty_shrinks_with_the_probes(box_probes):
    belief, history = box_probes
    prior_std = np.asarray(PRIOR_SIGMA)
    assert np.all(np.sqrt(belief.variance()) < 0.5 * prior_std)
    assert all(not info.tempered for *_, info in history)

"""The informativeness diagnostic (section III-D) on the long box."""

import numpy as np
import pytest

from wrt_drake.belief.grid import HIGH_UNCERTAINTY, PoseGrid
from wrt_drake.cli import main as cli_main
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.diagnostic import bhattacharyya, diagnose
from wrt_drake.planning.nominal import nominal_observations
from wrt_drake.task.object_goal import goal_grasp_region
from wrt_drake.task.wrt_library import wrt_set

GRID = PoseGrid.around((0.0, 0.0, 0.0), HIGH_UNCERTAINTY, shape=(21, 21, 13))


@pytest.fixture(scope="module")
def box():
    spec = load_object("box")
    geometry = object_geometry(spec)
    sdf = signed_distance_grid(geometry)
    wrts = wrt_set(spec, geometry)
    nominal = [(w.name, nominal_observations(w, sdf, GRID.poses().reshape(-1, 3))) for w in wrts]
    return spec, wrts, nominal


def test_the_goal_wrt_alone_cannot_tell_the_long_axis_displacement(box):
    spec, wrts, nominal = box
    report = diagnose(nominal[:1], GRID, goal_grasp_region(spec))
    assert not report.holds
    unresolved = report.unresolved
    # Every unresolved pose is a displacement along the box's long axis (x) beyond the goal tolerance.
    assert np.all(np.abs(unresolved[:, 1]) < GRID.spacing[1] / 2)
    assert np.all(np.abs(unresolved[:, 2]) < GRID.spacing[2] / 2)
    assert np.all(np.abs(unresolved[:, 0]) > spec.goal_grasp.tolerance.x_m)
    assert "along x" in report.summary()


def test_an_end_touch_clears_the_flag(box):
    spec, wrts, nominal = box
    with_end = [(name, n) for (name, n), w in zip(nominal, wrts) if w.kind == "goal" or "end" in w.name]
    assert len(with_end) >= 2
    assert diagnose(with_end, GRID, goal_grasp_region(spec)).holds


def test_the_coefficient_is_one_for_equal_and_zero_for_different_contact_sets(box):
    _, _, nominal = box
    n = nominal[0][1]
    masks = n.contact_mask
    a = int(np.nonzero(masks == 0)[0][0])
    b = int(np.nonzero(masks != 0)[0][0])
    assert bhattacharyya(n, np.array([a, b]), np.array([a, b])) == pytest.approx([1.0, 1.0])
    assert bhattacharyya(n, np.array([a]), np.array([b]))[0] == 0.0


def test_the_command_reports_and_sets_its_exit_status(capsys):
    assert cli_main(["diagnose", "--object", "box", "--goal-only"]) == 1
    assert "displacements along x" in capsys.readouterr().out
    assert cli_main(["diagnose", "--object", "box"]) == 0

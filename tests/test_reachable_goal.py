"""The final grasp when the goal WRT is out of the arm's reach at the MAP pose (issue 15): the procedures
grasp at a reachable pose of the belief instead of issuing a grasp the arm must refuse (no physics)."""

import numpy as np
import pytest

from wrt_drake.belief.grid import HIGH_UNCERTAINTY, Belief, PoseGrid
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.procedures import (GOAL_POSE_CANDIDATES, MAX_ACTIONS, OpenLoop, RrgGoal, RrgInfo,
                                           executable_goal_pose, prepare_search)
from wrt_drake.planning.risk import risk
from wrt_drake.task.object_goal import goal_grasp_region, goal_offset_region, goal_wrt
from wrt_drake.task.wrt_library import wrt_set

pytestmark = pytest.mark.xdist_group("search")

SIGMA = np.array(HIGH_UNCERTAINTY)
GRID = PoseGrid.around((0.0, 0.0, 0.0), SIGMA, shape=(21, 21, 13))
FORCED = MAX_ACTIONS - 1


def _reachable_beyond(x_min: float):
    """A stand-in for the arm: the goal WRT is executable only where the object is at x >= ``x_min``
    (the near side out of reach, as at the WAM's near cells); it records every pose it is asked about."""
    asked = []

    def feasible(w) -> bool:
        asked.append(np.asarray(w, dtype=float).copy())
        return bool(w[0] >= x_min - 1e-12)

    feasible.asked = asked
    return feasible


def _near_belief(spread_cells: int = 2) -> Belief:
    """A belief whose MAP pose is 2 cells toward -x from the grid's centre, spread over a few cells."""
    p = np.zeros(GRID.shape)
    i, j, k = (n // 2 for n in GRID.shape)
    i -= 2
    for di in range(-spread_cells, spread_cells + 1):
        for dj in range(-1, 2):
            p[i + di, j + dj, k] = np.exp(-0.5 * (di * di + dj * dj))
    return Belief(GRID, p / p.sum())


@pytest.fixture(scope="module")
def box():
    spec = load_object("box")
    geometry = object_geometry(spec)
    return spec, geometry, goal_grasp_region(spec)


def _best_reachable_by_brute_force(belief: Belief, region, x_min: float):
    """The least risk over every cell of the belief with mass that the stand-in arm reaches (an upper set
    of the candidates the procedure may try)."""
    cells = [GRID.pose(idx) for idx in zip(*np.nonzero(belief.p))]
    return min(risk(belief, region, w) for w in cells if w[0] >= x_min - 1e-12)


def test_the_goal_pose_is_the_reachable_one_of_least_risk(box):
    _, _, region = box
    belief = _near_belief()
    x_min = belief.map_pose()[0] + GRID.spacing[0]          # the MAP pose's own column is out of reach
    feasible = _reachable_beyond(x_min)
    w, rho = executable_goal_pose(belief, region, feasible)
    assert w[0] >= x_min - 1e-12 and not feasible(belief.map_pose())
    assert rho == pytest.approx(risk(belief, region, w), abs=1e-12)
    assert rho == pytest.approx(_best_reachable_by_brute_force(belief, region, x_min), abs=1e-12)
    assert rho > risk(belief, region)                       # a detour costs risk: the MAP grasp was the best


def test_no_reachable_pose_means_none_and_few_questions(box):
    _, _, region = box
    feasible = _reachable_beyond(10.0)
    assert executable_goal_pose(_near_belief(), region, feasible) is None
    assert len(feasible.asked) <= GOAL_POSE_CANDIDATES


def test_a_symmetric_object_is_grasped_at_a_turn_of_its_map_pose():
    """The can: every turn about its axis is a goal grasp, so where the MAP pose's turn is out of reach the
    same position at another turn has the same risk."""
    spec = load_object("can")
    region = goal_grasp_region(spec)
    belief = _near_belief(spread_cells=0)
    w_map = belief.map_pose()

    def feasible(w):
        return abs(w[0] - w_map[0]) < 1e-9 and abs(w[1] - w_map[1]) < 1e-9 and abs(w[2] - w_map[2]) > 0.1

    w, rho = executable_goal_pose(belief, region, feasible)
    np.testing.assert_allclose(w[:2], w_map[:2], atol=1e-12)
    assert feasible(w) and rho == pytest.approx(risk(belief, region), abs=1e-9)


def test_rrg_info_at_the_action_limit_grasps_where_the_arm_reaches(box):
    """The forced grasp after the ninth action: the MAP pose out of reach, RRG-Info grasps at a reachable
    pose of the belief (before, it issued the MAP grasp and the episode ended ``unreachable``)."""
    spec, geometry, region = box
    belief = _near_belief()
    x_min = belief.map_pose()[0] + GRID.spacing[0]
    feasible = _reachable_beyond(x_min)
    search = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), GRID, SIGMA, region,
                            feasible=feasible)
    decision = RrgInfo(search, delta=0.1, depth=1, wrt_feasible=lambda wrt, w: True).decide(
        belief, actions_taken=FORCED)
    assert decision.final and decision.wrt.kind == "goal" and feasible(decision.w_hat)
    assert decision.risk == pytest.approx(_best_reachable_by_brute_force(belief, region, x_min), abs=1e-12)
    assert "out of reach at the MAP pose" in decision.reason


def test_rrg_info_before_the_limit_grasps_elsewhere_only_when_it_is_safe(box):
    """Not at the limit: a reachable pose is grasped only when its risk is below delta; else the procedure
    goes on gathering information."""
    spec, geometry, region = box
    belief = _near_belief(spread_cells=1)
    x_min = belief.map_pose()[0] + GRID.spacing[0]
    feasible = _reachable_beyond(x_min)
    search = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), GRID, SIGMA, region,
                            feasible=feasible)
    rho_elsewhere = _best_reachable_by_brute_force(belief, region, x_min)
    assert 0.0 < rho_elsewhere < 1.0
    above = RrgInfo(search, delta=min(0.999, rho_elsewhere + 0.05), depth=1, wrt_feasible=lambda wrt, w: True)
    decision = above.decide(belief, actions_taken=0)
    assert decision.final and feasible(decision.w_hat)
    below = RrgInfo(search, delta=rho_elsewhere / 2, depth=1, wrt_feasible=lambda wrt, w: True)
    decision = below.decide(belief, actions_taken=0)
    assert not decision.final and decision.wrt.kind != "goal"


def test_rrg_goal_and_open_loop_grasp_where_the_arm_reaches(box):
    spec, _, region = box
    belief = _near_belief()
    x_min = belief.map_pose()[0] + GRID.spacing[0]
    feasible = _reachable_beyond(x_min)
    forced = RrgGoal(goal_wrt(spec), region, delta=0.1, goal_feasible=feasible).decide(belief, FORCED)
    assert forced.final and feasible(forced.w_hat)
    probe = RrgGoal(goal_wrt(spec), region, delta=1e-6, goal_feasible=feasible).decide(belief, 0)
    assert not probe.final and feasible(probe.w_hat)
    once = OpenLoop(goal_wrt(spec), region, goal_feasible=feasible).decide(belief, 0)
    assert once.final and feasible(once.w_hat)


def test_without_a_feasibility_model_the_procedures_grasp_at_the_map_pose(box):
    """The floating hand (no reachability model): the MAP pose, as before."""
    spec, geometry, region = box
    belief = _near_belief()
    search = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), GRID, SIGMA, region)
    for procedure in (RrgInfo(search, delta=0.1, depth=1), RrgGoal(goal_wrt(spec), region, delta=0.1),
                      OpenLoop(goal_wrt(spec), region)):
        decision = procedure.decide(belief, actions_taken=FORCED)
        assert decision.final
        np.testing.assert_array_equal(decision.w_hat, belief.map_pose())


def test_only_poses_below_the_risk_asked_for_are_checked(box):
    """Before the action limit a detour is taken only below delta, so the arm is not asked about the rest
    (each question is inverse kinematics along a whole WRT)."""
    _, _, region = box
    belief = _near_belief()
    feasible = _reachable_beyond(belief.map_pose()[0] + GRID.spacing[0])
    least = min(risk(belief, region, GRID.pose(idx)) for idx in zip(*np.nonzero(belief.p)))
    assert executable_goal_pose(belief, region, feasible, below=least) is None
    assert feasible.asked == []


def test_on_an_adaptive_grid_window_rrg_info_reorients_a_pitcher_turned_out_of_reach():
    """Seed 9102, trial 3: the pitcher 0.13 m nearer the WAM, turned 65 deg, its belief on the adaptive grid's
    fine window (a few degrees wide). A 45 deg turn moves every cell off the window; the search used to model
    that as no turn at all, so every WRT tied at risk 1 and the arm touched the body eight times and ended
    ``unreachable``. Modelled as a turn of the whole belief, a re-orientation to where the arm reaches wins."""
    from wrt_drake.belief.refinement import from_config
    from wrt_drake.scenario import Scenario
    from wrt_drake.systems.closed_loop import goal_feasibility

    scenario = Scenario(robot="wam", object="brita_pitcher")
    spec = load_object("brita_pitcher")
    geometry = object_geometry(spec)
    feasible = goal_feasibility(scenario, goal_wrt(spec), spec)
    here = np.array([-0.13, 0.023, np.deg2rad(65.0)])
    window = from_config(scenario.belief).window(here)
    w_map = window.pose(tuple(n // 2 for n in window.shape))
    assert not feasible(w_map)
    wrts = wrt_set(spec, geometry, robot="wam")
    sigma = np.asarray(window.half_extent) / 3.0
    search = prepare_search(wrts, signed_distance_grid(geometry), window, sigma, goal_offset_region(spec),
                            feasible=feasible, com_O=geometry.center_of_mass)
    belief = Belief.gaussian(window, sigma / 2)
    decision = RrgInfo(search, delta=0.1, depth=2, wrt_feasible=lambda wrt, w: True).decide(belief, actions_taken=1)
    assert not decision.final and decision.wrt.kind == "reorient", decision.reason
    turned = search.turned_pose(w_map, decision.wrt.reorientation_angle)
    assert feasible(turned)

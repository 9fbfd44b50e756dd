"""Nominal observations, their reduction, and the lookahead search (no physics simulation)."""

import numpy as np
import pytest

from wrt_drake.belief.grid import HIGH_UNCERTAINTY, Belief, PoseGrid
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning.nominal import nominal_observations
from wrt_drake.planning.procedures import RrgInfo, prepare_search
from wrt_drake.planning.reduction import REST
from wrt_drake.robot import barrett
from wrt_drake.task.object_goal import goal_grasp_region, goal_wrt
from wrt_drake.task.wrt_library import wrt_set

pytestmark = pytest.mark.xdist_group("search")

SIGMA = np.array(HIGH_UNCERTAINTY)
GRID = PoseGrid.around((0.0, 0.0, 0.0), SIGMA, shape=(21, 21, 13))


def _search_for(name: str):
    spec = load_object(name)
    geometry = object_geometry(spec)
    return spec, prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), GRID, SIGMA,
                                goal_grasp_region(spec))


@pytest.fixture(scope="module")
def box_search():
    return _search_for("box")


@pytest.fixture(scope="module")
def drill_search():
    return _search_for("power_drill")


@pytest.mark.parametrize("centre", [(0.0, 0.0, 0.0), (0.06, -0.04, 0.5)])
@pytest.mark.parametrize("name", ["power_drill", "toblerone"])
def test_the_search_leaf_is_the_risk_of_the_map_grasp(name, centre):
    """rho_0 at a leaf, from the search's offset tables, is rho(tau*(w_hat), b) as the decision procedures
    compute it: on a grid centred anywhere (the tables are by offset), and for the toblerone also with a
    third of the mass on poses 120 deg from the MAP pose, which its goal grasp grasps as well, though their
    offset is off the search's lattice. (Depth 0 needs no WRT. The search rounds offsets to its lattice,
    hence the tolerance.)"""
    from wrt_drake.planning.risk import risk, turned_poses
    from wrt_drake.planning.search import LookaheadSearch
    from wrt_drake.task.object_goal import goal_offset_region

    region = goal_offset_region(load_object(name))
    grid = PoseGrid(center=centre, half_extent=(0.03, 0.03, np.pi / 2), shape=(31, 31, 37))
    search = LookaheadSearch(grid, [], region)
    cells = grid.poses().reshape(-1, 3)
    spread = np.array([0.003, 0.003, 0.02])
    rng = np.random.default_rng(3)
    for _ in range(3):
        w = np.asarray(centre) + rng.normal(0.0, [0.005, 0.005, 0.1])
        lumps = [(w, 1.0)]
        if name == "toblerone":      # the MAP pose at -60 deg, the second lump at +60 deg: 120 deg apart, on
            w[2] -= np.pi / 3        # the grid, but off the lattice of offsets (+-90 deg)
            lumps = [(w, 2 / 3), (turned_poses(w[None], region.symmetry_turns()[1])[0], 1 / 3)]
        p = np.zeros(len(cells))
        for pose, mass in lumps:
            d = cells - pose
            d[:, 2] = (d[:, 2] + np.pi) % (2 * np.pi) - np.pi
            lump = np.exp(-0.5 * np.sum((d / spread) ** 2, axis=1))
            p += mass * lump / lump.sum()
        belief = Belief(grid, p.reshape(grid.shape))
        expected = risk(belief, region)
        assert expected < 0.7
        assert search.search(belief.p, depth=0).value == pytest.approx(expected, abs=0.03), (w, expected)


@pytest.mark.slow
def test_nominal_observations_feel_the_object_where_it_is_and_nothing_where_it_is_not():
    spec = load_object("can")
    sdf = signed_distance_grid(object_geometry(spec))
    offsets = np.array([[0.0, 0.0, 0.0], [0.0, 0.4, 0.0], [0.02, 0.0, 0.0]])
    nominal = nominal_observations(goal_wrt(spec), sdf, offsets, use_cache=False)
    tips = [barrett.SENSORS.index(barrett.sensor_by_name(f"f{i}_tip_ft")) for i in (1, 2, 3)]
    assert nominal.contact_mask[1] == 0                      # the can is 40 cm away: nothing felt
    assert nominal.contact_mask[0] != 0
    for row in (0, 2):
        for slot, k in enumerate(tips):
            if nominal.contact_mask[row] >> k & 1:
                # A fingertip reading lies on the can's surface at that offset (radius 33 mm about its axis).
                p = nominal.tip_location[row, slot]
                assert abs(np.hypot(p[0] - offsets[row, 0], p[1] - offsets[row, 1]) - 0.033) < 0.006


def test_reduction_keeps_contact_sets_apart_and_few_clusters(box_search):
    _, search = box_search
    for action in search.actions:
        obs = action.observations
        assert 1 <= obs.num_clusters <= 150
        labels = obs.labels
        for c in range(obs.num_clusters):
            assert np.all(labels[labels == c] == c)
        assert len(np.unique(obs.masks)) <= obs.num_clusters
        assert np.any(labels != REST)


@pytest.mark.parametrize("which", ["box", "drill"])
def test_deeper_search_never_has_a_higher_root_risk(which, box_search, drill_search):
    _, search = box_search if which == "box" else drill_search
    rng = np.random.default_rng(1)
    beliefs = [Belief.gaussian(GRID, SIGMA), Belief.gaussian(GRID, SIGMA / 2, mean=(0.01, -0.01, 0.1))]
    beliefs += [Belief(GRID, rng.random(GRID.shape) ** 8)]
    for belief in beliefs:
        depth1 = search.search(belief.p, 1).value
        depth2 = search.search(belief.p, 2).value
        assert depth2 <= depth1 + 1e-9


def test_root_ties_are_broken_by_the_shallower_lookahead(drill_search):
    """From the drill's broad prior a depth-3 search finds every WRT reaching the leaf risk's floor: the
    values tie, and the first WRT (the goal) used to win by its place in the list. The tie is now broken by
    the depth-2 values, and a tie there by the depth-1 values; ``allowed`` limits the choice."""
    from wrt_drake.planning.search import TIE_TOLERANCE

    _, search = drill_search
    prior = Belief.gaussian(GRID, SIGMA)
    deep, shallow = search.search(prior.p, 3), search.search(prior.p, 2)
    assert max(deep.values) - min(deep.values) <= TIE_TOLERANCE          # every WRT ties at depth 3
    assert deep.choice == int(np.argmin(shallow.values)) != 0            # the best at depth 2, not the goal
    assert deep.tiebreak[0][0] == 2 and deep.tiebreak[0][1] == pytest.approx(dict(enumerate(shallow.values)))
    assert deep.value == deep.values[deep.choice]
    # Only the goal and the first information WRT allowed: the better of the two at depth 2.
    limited = search.search(prior.p, 3, allowed=[0, 1])
    assert limited.choice == int(np.argmin(shallow.values[:2]))
    # A tie at depth 2 (two WRTs at the floor) is broken at depth 1, among the tied ones only.
    belief = Belief.gaussian(GRID, SIGMA / 2, mean=(0.01, -0.01, 0.1))
    two, one = search.search(belief.p, 2), search.search(belief.p, 1)
    tied = [j for j, v in enumerate(two.values) if v <= min(two.values) + TIE_TOLERANCE]
    assert len(tied) >= 2 and len(tied) < len(two.values)
    assert two.choice == min(tied, key=lambda j: one.values[j])
    assert set(two.tiebreak[0][1]) == set(tied)
    with pytest.raises(ValueError, match="no WRT is allowed"):
        search.search(prior.p, 1, allowed=[])


def test_on_the_long_box_an_end_touch_is_chosen_when_only_x_is_unknown(box_search):
    spec, search = box_search
    # y and theta known, x (the long axis) uncertain: the goal grasp in the middle cannot tell x.
    belief = Belief.gaussian(GRID, (0.05, 0.004, 0.02))
    result = search.search(belief.p, 1)
    assert search.actions[result.choice].wrt.kind == "info"
    assert result.value < result.values[0]                   # better than probing with the goal WRT


def test_on_the_drill_at_high_uncertainty_rrg_info_gathers_information(drill_search):
    """The goal WRT on the drill's near-cylindrical grip cannot resolve its orientation (the diagnostic
    flags pure turns); at the high-uncertainty prior RRG-Info picks an information WRT instead."""
    from wrt_drake.planning.diagnostic import diagnose

    spec, search = drill_search
    goal_only = diagnose([(search.actions[0].wrt.name, nominal_observations(
        search.actions[0].wrt, signed_distance_grid(object_geometry(spec)), GRID.poses().reshape(-1, 3)))],
        GRID, goal_grasp_region(spec))
    assert not goal_only.holds
    assert np.all(np.abs(goal_only.unresolved[:, :2]) < GRID.spacing[:2] / 2)     # pure turns
    procedure = RrgInfo(search, delta=0.1, depth=2)
    decision = procedure.decide(Belief.gaussian(GRID, SIGMA), actions_taken=0)
    assert not decision.final and decision.wrt.kind == "info"


def test_when_the_goal_grasp_is_out_of_the_wams_reach_rrg_info_reorients():
    """The pitcher turned to about -55 deg (its handle away from the WAM at its default mount): the WAM cannot
    execute its goal WRT there, though the pose is known.
    The search, which models reachability and the turn, chooses a re-orientation that makes it feasible."""
    from wrt_drake.scenario import scenario_from_dict
    from wrt_drake.systems.closed_loop import goal_feasibility

    spec = load_object("brita_pitcher")
    geometry = object_geometry(spec)
    feasible = goal_feasibility(scenario_from_dict({"robot": "wam", "object": "brita_pitcher"}), goal_wrt(spec))
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.02, 0.02, np.deg2rad(20.0)), shape=(11, 11, 13))
    turned = grid.poses()[grid.index_of((0.0, 0.0, np.deg2rad(-55.0)))]
    assert feasible((0.0, 0.0, 0.0)) and not feasible(turned)
    search = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), grid,
                            np.array([0.02, 0.02, np.deg2rad(20.0)]), goal_grasp_region(spec), feasible=feasible,
                            com_O=geometry.center_of_mass)
    known = np.zeros(grid.shape)
    known[grid.index_of((0.0, 0.0, np.deg2rad(-55.0)))] = 1.0
    decision = RrgInfo(search, delta=0.1, depth=1).decide(Belief(grid, known), actions_taken=0)
    assert not decision.final and decision.wrt.kind == "reorient"
    assert decision.wrt.reorientation_angle > 0            # turning back toward the reachable orientations
    assert "out of reach" in decision.reason


def test_rrg_info_does_not_reorient_when_the_goal_grasp_is_in_reach():
    """Re-orientation is for a goal grasp the arm cannot execute: with the goal in the WAM's reach at the MAP
    pose and only re-orientations besides it, RRG-Info probes with the goal WRT instead of turning the
    pitcher (the search values a turn's observations like a touch's, and repeated turns took the drill past
    the belief's range)."""
    from wrt_drake.scenario import scenario_from_dict
    from wrt_drake.systems.closed_loop import goal_feasibility

    spec = load_object("brita_pitcher")
    geometry = object_geometry(spec)
    feasible = goal_feasibility(scenario_from_dict({"robot": "wam", "object": "brita_pitcher"}), goal_wrt(spec))
    assert feasible((0.0, 0.0, 0.0))
    wrts = [w for w in wrt_set(spec, geometry, robot="wam") if w.kind in ("goal", "reorient")]
    assert [w.kind for w in wrts].count("reorient") >= 2
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.02, 0.02, np.deg2rad(20.0)), shape=(11, 11, 13))
    search = prepare_search(wrts, signed_distance_grid(geometry), grid, np.array([0.02, 0.02, np.deg2rad(20.0)]),
                            goal_grasp_region(spec), feasible=feasible, com_O=geometry.center_of_mass)
    spread = np.zeros(grid.shape)
    centre = grid.index_of((0.0, 0.0, 0.0))
    spread[centre[0] - 3:centre[0] + 4, centre[1] - 3:centre[1] + 4, centre[2] - 1:centre[2] + 2] = 1.0
    offered = []
    real_search = search.search

    def recording_search(p, depth, grid=None, allowed=None):
        offered.append([search.actions[j].wrt.kind for j in allowed])
        return real_search(p, depth, grid=grid, allowed=allowed)

    search.search = recording_search
    decision = RrgInfo(search, delta=0.1, depth=1).decide(Belief(grid, spread / spread.sum()), actions_taken=0)
    assert offered == [["goal"]], offered
    assert not decision.final and decision.wrt.kind == "goal", decision.reason

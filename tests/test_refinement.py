"""The adaptive grid: window mass, refining, re-centring, coarsening, and searching on a moved window."""

import numpy as np
import pytest

from wrt_drake.belief.grid import HIGH_UNCERTAINTY, LOW_UNCERTAINTY, Belief, PoseGrid, initial_belief
from wrt_drake.belief.refinement import GridRefinement, from_config
from wrt_drake.scenario import BeliefConfig

FINE = GridRefinement(half_extent=tuple(3 * np.asarray(LOW_UNCERTAINTY)))
HIGH = initial_belief((0.0, 0.0, 0.0), HIGH_UNCERTAINTY).grid
LOW = initial_belief((0.0, 0.0, 0.0), LOW_UNCERTAINTY).grid


def concentrated(grid: PoseGrid, around, sigma, rng=None) -> Belief:
    belief = Belief.gaussian(grid, sigma, mean=around)
    if rng is not None:  # some texture, so that a resampling that mixes cells up would show
        belief = Belief(grid, belief.p * rng.uniform(0.5, 1.5, grid.shape))
    return belief


def sampled_window_mass(belief: Belief, refinement: GridRefinement, center, n: int = 9) -> float:
    """M(c) by brute force: n^3 poses uniform in every cell, counted where they fall inside V(c)."""
    ticks = (np.arange(n) + 0.5) / n - 0.5
    offsets = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), -1).reshape(-1, 3) * belief.grid.spacing
    W = belief.grid.poses()[..., None, :] + offsets
    d = W - np.asarray(center)
    d[..., 2] = (d[..., 2] + np.pi) % (2 * np.pi) - np.pi
    inside = np.all(np.abs(d) <= np.asarray(refinement.half_extent), axis=-1).mean(axis=-1)
    return float((belief.p * inside).sum())


@pytest.mark.slow
def test_the_window_mass_counts_the_part_of_each_cell_inside_the_window():
    belief = concentrated(HIGH, (0.004, -0.006, 0.05), (0.02, 0.015, 0.1), np.random.default_rng(0))
    for center in [(0.0, 0.0, 0.0), (0.013, -0.021, 0.11), (-0.05, 0.02, -1.2)]:
        exact = FINE.window_mass(belief, center)
        assert exact == pytest.approx(sampled_window_mass(belief, FINE, center), abs=0.01)  # 9 samples a cell
    assert 0.0 < FINE.window_mass(belief, (0.0, 0.0, 0.0)) < 1.0
    # All the mass in one cell whose x interval the window's edge halves: exactly half of it is inside.
    one = np.zeros(HIGH.shape)
    one[20, 15, 12] = 1.0
    cell = HIGH.pose((20, 15, 12))
    edge = (cell[0] - FINE.half_extent[0], cell[1], cell[2])
    assert FINE.window_mass(Belief(HIGH, one), edge) == pytest.approx(0.5)


def test_a_spread_belief_stays_on_its_grid():
    prior = initial_belief((0.0, 0.0, 0.0), HIGH_UNCERTAINTY)
    same, refined = FINE.apply(prior)
    assert refined is None and same is prior


def test_a_concentrated_belief_moves_onto_the_fine_window_at_its_map_pose():
    rng = np.random.default_rng(1)
    coarse = concentrated(HIGH, (0.021, -0.013, 0.26), (0.006, 0.006, 0.02), rng)
    fine, refined = FINE.apply(coarse)
    assert refined is not None and refined.kind == "refined"
    assert FINE.on_lattice(fine.grid) and not FINE.on_lattice(coarse.grid)
    assert np.allclose(fine.grid.center, coarse.map_pose())
    # Nothing is dropped: the window holds M(w_hat), the remainder (the coarse cells' parts outside) the rest.
    inside = FINE.window_mass(coarse, coarse.map_pose())
    assert refined.remainder_mass == pytest.approx(1.0 - inside, abs=1e-12) and fine.remainder_mass == refined.remainder_mass
    assert 0.0 < refined.remainder_mass <= 1.0 - FINE.min_mass
    assert fine.remainder.grid == coarse.grid
    # Every coarse cell's mass is kept: its part inside the window went to the fine cells whose centres lie
    # in it, shared equally, the part outside stayed in the remainder.
    W = fine.grid.poses().reshape(-1, 3)
    parent = np.array([np.ravel_multi_index(coarse.grid.index_of(w), coarse.grid.shape) for w in W])
    window_mass = (1.0 - fine.remainder_mass) * fine.p.ravel()
    per_parent = np.bincount(parent, weights=window_mass, minlength=coarse.p.size)
    assert per_parent + fine.remainder.p.ravel() == pytest.approx(coarse.p.ravel(), abs=1e-15)
    for c in np.unique(parent)[:: 7]:
        shares = window_mass[parent == c]
        assert np.allclose(shares, shares[0], rtol=1e-9, atol=0.0)


def test_a_finer_grid_than_the_window_is_never_coarsened_by_refining():
    known = initial_belief((0.0, 0.0, 0.0), (0.001, 0.001, np.deg2rad(0.1)))
    assert not FINE.finer_than(known.grid)
    assert FINE.apply(known)[1] is None


def test_the_window_follows_a_map_pose_that_wanders_off_its_centre_by_an_exact_shift():
    window = FINE.window((0.0, 0.0, 0.0))
    drifted = concentrated(window, (0.02, -0.018, 0.0), (0.003, 0.003, 0.02), np.random.default_rng(2))
    moved, refined = FINE.apply(drifted)
    assert refined is not None and refined.kind == "recentred"
    assert np.allclose(moved.grid.center, drifted.map_pose()) and FINE.on_lattice(moved.grid)
    # Every fine cell of the new window that the old one also had keeps its probability (up to normalisation).
    old = {tuple(np.round(w, 9)): p for w, p in zip(window.poses().reshape(-1, 3), drifted.p.ravel())}
    pairs = [(old[key], p) for w, p in zip(moved.grid.poses().reshape(-1, 3), moved.p.ravel())
             if (key := tuple(np.round(w, 9))) in old]
    a, b = np.array(pairs).T
    assert len(pairs) > 0.3 * moved.p.size and np.allclose(b, a * (b.sum() / a.sum()))
    # A MAP pose near the centre leaves the window where it is.
    centred = concentrated(window, (0.002, 0.0, 0.0), (0.003, 0.003, 0.02))
    assert FINE.apply(centred)[1] is None


def test_a_low_level_belief_follows_its_map_pose_on_its_own_grid():
    """The scenario's window is longer in theta than the low prior grid; a low-level belief that drifts is
    re-centred with its own grid's shape (the search prepared on that grid indexes it), never coarsened."""
    from dataclasses import replace

    refinement = replace(from_config(BeliefConfig(uncertainty="low")), home=LOW)
    assert refinement.shape != LOW.shape and refinement.same_cells(LOW)
    drifted = concentrated(LOW, (0.022, -0.02, 0.0), (0.003, 0.003, 0.02), np.random.default_rng(3))
    moved, how = refinement.apply(drifted)
    assert how is not None and how.kind == "recentred"
    assert moved.grid.shape == LOW.shape and np.allclose(moved.grid.spacing, LOW.spacing)
    assert np.allclose(moved.grid.center, drifted.map_pose())
    # An exact shift: the cells both grids have keep their probabilities (up to normalisation).
    old = {tuple(np.round(w, 9)): p for w, p in zip(LOW.poses().reshape(-1, 3), drifted.p.ravel())}
    a, b = np.array([(old[key], p) for w, p in zip(moved.grid.poses().reshape(-1, 3), moved.p.ravel())
                     if (key := tuple(np.round(w, 9))) in old]).T
    assert np.allclose(b, a * (b.sum() / a.sum()))
    # The cells left behind are kept, on the home grid (the same cells): nothing is dropped.
    assert how.remainder_mass == pytest.approx(1.0 - a.sum() / drifted.p.sum(), abs=1e-9) and how.remainder_mass < 0.01
    assert moved.remainder.grid == LOW and moved.remainder.p.sum() + (1 - moved.remainder_mass) == pytest.approx(1.0)
    assert refinement.coarsen(moved) is moved
    # Near its centre it stays where it is.
    assert refinement.apply(concentrated(LOW, (0.005, 0.0, 0.0), (0.003, 0.003, 0.02)))[1] is None


def test_a_belief_is_coarsened_onto_its_home_grid_before_a_turn_mass_in_the_containing_cells():
    from dataclasses import replace

    refinement = replace(FINE, home=HIGH)
    fine, _ = refinement.apply(concentrated(HIGH, (0.02, 0.0, 0.0), (0.004, 0.004, 0.02)))
    back = refinement.coarsen(fine)
    assert back.grid == HIGH and back.p.sum() == pytest.approx(1.0)
    for w, p in zip(fine.grid.poses().reshape(-1, 3)[::97], fine.p.ravel()[::97]):
        assert back.p[HIGH.index_of(w)] >= p - 1e-15
    assert refinement.coarsen(back) is back            # not on the fine lattice: left alone


def test_the_scenario_names_the_refinement_or_turns_it_off():
    on = from_config(BeliefConfig(uncertainty="high"))
    # the low level's cells (its grid's spacing), over +-3 cm and 49 theta cells
    assert on.half_extent == pytest.approx((0.03, 0.03, np.deg2rad(9.0) * 49 / 25))
    assert on.shape == (31, 31, 49)
    assert np.allclose(on.window((0.0, 0.0, 0.0)).spacing, LOW.spacing)
    assert from_config(BeliefConfig(uncertainty="high", refined_grid="off")) is None
    # the low level itself is never refined (its cells are already the fine ones)
    assert not from_config(BeliefConfig(uncertainty="low")).finer_than(LOW)


def test_a_belief_spread_over_three_theta_cells_of_the_high_grid_fits_the_window():
    """sigma_theta 4 deg on 7.2 deg cells: a fifth of the mass is in the MAP cell's theta neighbours, which
    a +-9 deg window covers by 5.4 / 7.2 only; the scenario's window (+-17.6 deg) holds them whole."""
    belief = concentrated(HIGH, (0.0, 0.0, 0.0), (0.004, 0.004, np.deg2rad(4.0)))
    window = from_config(BeliefConfig(uncertainty="high"))
    assert window.window_mass(belief, belief.map_pose()) >= 0.99
    assert FINE.window_mass(belief, belief.map_pose()) < 0.99
    refined, how = window.apply(belief)
    assert how is not None and how.kind == "refined" and refined.grid.shape == (31, 31, 49)


@pytest.mark.slow
def test_the_estimator_refines_once_probes_have_concentrated_the_belief():
    """Probing the long box at a known pose from the high prior: the belief ends on the fine lattice, around
    the true pose (section IV's observation model on both grids)."""
    from wrt_drake import poses
    from wrt_drake.belief.estimator import StateEstimator
    from wrt_drake.objects.geometry import object_geometry
    from wrt_drake.objects.spec import load_object
    from wrt_drake.task.geometric_execution import GeometricExecutor
    from wrt_drake.task.object_goal import goal_wrt
    from wrt_drake.task.wrt_library import wrt_set

    spec = load_object("box")
    geometry = object_geometry(spec)
    estimator = StateEstimator.for_object(geometry, refinement=FINE)
    start = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.3, 0.0, 0.4]))
    executor = GeometricExecutor(estimator.observation_model.sdf, start)
    w_true = np.array([0.012, -0.02, 0.2])
    belief = initial_belief((0.0, 0.0, 0.0), HIGH_UNCERTAINTY)
    wrts = {w.name: w for w in wrt_set(spec, geometry)}
    kinds = []
    for _ in range(4):
        for wrt in (goal_wrt(spec), *[w for w in wrts.values() if w.kind == "info"]):
            belief, info = estimator.update(belief, executor.execute(wrt, belief.X_WO_map(), w_true))
            kinds.append(None if info.refined is None else info.refined.kind)
    assert "refined" in kinds and FINE.on_lattice(belief.grid)
    error = np.abs(belief.map_pose() - w_true)
    assert error[0] < 0.005 and error[1] < 0.005 and error[2] < np.deg2rad(3.0)


def test_the_search_on_a_moved_window_is_the_search_on_the_window_at_the_origin():
    """Invariance: every offset is taken from the MAP pose, so a window moved by a translation searches the
    same (a turn of the window would turn the offsets off the lattice, so only x, y move here)."""
    from wrt_drake.geometry.sdf import signed_distance_grid
    from wrt_drake.objects.geometry import object_geometry
    from wrt_drake.objects.spec import load_object
    from wrt_drake.planning.procedures import RrgInfo, prepare_search
    from wrt_drake.task.object_goal import goal_offset_region
    from wrt_drake.task.wrt_library import wrt_set

    spec = load_object("box")
    geometry = object_geometry(spec)
    small = GridRefinement(half_extent=FINE.half_extent, shape=(15, 15, 9))
    origin = small.window((0.0, 0.0, 0.0))
    sigma = np.asarray(small.half_extent) / 3
    search = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry), origin, sigma,
                            goal_offset_region(spec))
    p = concentrated(origin, (0.004, -0.002, 0.03), sigma / 2, np.random.default_rng(3)).p
    at_origin = search.search(p, 1, grid=origin)
    moved = small.window((0.31, -0.12, 0.0))
    elsewhere = search.search(p, 1, grid=moved)
    assert elsewhere.choice == at_origin.choice
    assert np.allclose(elsewhere.values, at_origin.values, atol=1e-12)
    with pytest.raises(ValueError, match="cells of"):
        search.search(p, 1, grid=HIGH)
    coarse = prepare_search(wrt_set(spec, geometry), signed_distance_grid(geometry),
                            PoseGrid.around((0.0, 0.0, 0.0), HIGH_UNCERTAINTY, shape=(15, 15, 9)),
                            np.asarray(HIGH_UNCERTAINTY), goal_offset_region(spec))
    procedure = RrgInfo(coarse, delta=0.1, refined_search=search)
    assert procedure.search_for(moved) is search and procedure.search_for(coarse.grid) is coarse

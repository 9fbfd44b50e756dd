"""The adaptive grid keeps all the mass: a refine keeps what falls outside the window as a coarse remainder,
the risk counts it as failure, a bump can push the window's mass out into it, and a belief whose object is
observed outside its window leaves the window and follows it."""

from dataclasses import replace

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.belief.grid import HIGH_UNCERTAINTY, Belief, PoseGrid, Remainder, initial_belief
from wrt_drake.belief.refinement import from_config
from wrt_drake.belief.transition import BumpModel
from wrt_drake.scenario import BeliefConfig

pytestmark = pytest.mark.xdist_group("estimator")

HIGH = initial_belief((0.0, 0.0, 0.0), HIGH_UNCERTAINTY).grid
WINDOW = replace(from_config(BeliefConfig(uncertainty="high")), home=HIGH)


def concentrated_with_tail(center, sigma, tail: float) -> Belief:
    """A Gaussian about ``center`` holding ``1 - tail`` of the mass, the rest spread uniformly over HIGH."""
    peak = Belief.gaussian(HIGH, sigma, mean=center).p
    return Belief(HIGH, (1.0 - tail) * peak + tail / peak.size)


def sampled_inside(belief: Belief, center, half_extent, n: int = 7) -> float:
    """The mass inside the box of ``half_extent`` about ``center`` by brute force: n^3 poses uniform in
    every cell, counted where they fall inside."""
    ticks = (np.arange(n) + 0.5) / n - 0.5
    offsets = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), -1).reshape(-1, 3) * belief.grid.spacing
    d = belief.grid.poses()[..., None, :] + offsets - np.asarray(center)
    d[..., 2] = (d[..., 2] + np.pi) % (2 * np.pi) - np.pi
    inside = np.all(np.abs(d) <= np.asarray(half_extent), axis=-1).mean(axis=-1)
    return float((belief.p * inside).sum())


def test_a_refine_keeps_the_mass_outside_the_window_and_the_risk_counts_it():
    from wrt_drake.objects.spec import load_object
    from wrt_drake.planning.risk import risk
    from wrt_drake.task.object_goal import goal_offset_region

    coarse = concentrated_with_tail((0.01, -0.02, 0.1), (0.004, 0.004, np.deg2rad(2.0)), tail=0.006)
    fine, how = WINDOW.apply(coarse)
    assert how is not None and how.kind == "refined" and WINDOW.on_lattice(fine.grid)
    # All the mass is kept: the window's share and the remainder's sum to 1, and the remainder is the mass
    # outside the window (counted by brute force on the coarse belief).
    outside = 1.0 - sampled_inside(coarse, fine.grid.center, fine.grid.half_extent)
    assert fine.remainder_mass == pytest.approx(outside, abs=2e-4) and fine.remainder_mass > 0.005
    assert (1.0 - fine.remainder_mass) + fine.remainder.p.sum() == pytest.approx(1.0, abs=1e-12)
    assert fine.p.sum() == pytest.approx(1.0)
    # The risk counts the remainder as failure: rho = r + (1 - r) rho_V >= r.
    region = goal_offset_region(load_object("box"))
    window_only = Belief(fine.grid, fine.p)
    r = fine.remainder_mass
    assert risk(fine, region) >= r
    assert risk(fine, region) == pytest.approx(r + (1 - r) * risk(window_only, region), abs=1e-12)
    # A copy carries the remainder (and is a copy).
    twin = fine.copy()
    assert twin.remainder_mass == r and twin.remainder.p is not fine.remainder.p


def test_a_remainder_cannot_hold_all_the_mass():
    from wrt_drake.belief.grid import BeliefError

    with pytest.raises(BeliefError, match="remainder holds all the mass"):
        Remainder(HIGH, np.full(HIGH.shape, 1.0 / HIGH.num_cells))


def test_a_bump_out_of_the_window_moves_its_mass_into_the_remainder():
    """Three unit pushes along +x through the centre of mass: the bump component (p_b = 0.2) moves 3 cm, to
    the window's edge, so about half of it (0.1 of the belief) lands outside the window: in the remainder,
    beyond the edge, not piled up on the window's last cells."""
    from wrt_drake.belief.mixture import predict_contact_mixture

    fine, _ = WINDOW.apply(concentrated_with_tail((0.0, 0.0, 0.0), (0.003, 0.003, np.deg2rad(2.0)), tail=0.0))
    assert fine.remainder_mass < 1e-6
    com = np.array([0.0, 0.0, 0.05])
    points = np.tile([-0.04, 0.0, 0.05], (3, 1))
    normals = np.tile([-1.0, 0.0, 0.0], (3, 1))
    model = BumpModel()
    moved = predict_contact_mixture(fine, com, points, normals, model, outside=HIGH)
    assert (1.0 - moved.remainder_mass) + moved.remainder.p.sum() == pytest.approx(1.0, abs=1e-12)
    assert moved.remainder_mass == pytest.approx(0.5 * model.p_bump, abs=0.01)
    rx = moved.remainder.p.sum(axis=(1, 2)) @ HIGH.xs / moved.remainder_mass
    assert rx > fine.grid.center[0] + fine.grid.half_extent[0]       # beyond the window's +x edge
    assert moved.mean()[0] == pytest.approx(0.0, abs=0.006)            # the window keeps the staying mass


@pytest.mark.slow
def test_a_belief_follows_an_object_observed_outside_its_window():
    """The belief is refined about one pose, but the box is 6 cm away (pushed there, say): probes at the MAP
    pose miss it or touch it where only poses outside the window explain, the remainder's posterior grows,
    the belief leaves the window and ends about the true pose (refined there again)."""
    from wrt_drake.belief.estimator import StateEstimator
    from wrt_drake.objects.geometry import object_geometry
    from wrt_drake.objects.spec import load_object
    from wrt_drake.task.geometric_execution import GeometricExecutor
    from wrt_drake.task.object_goal import goal_wrt
    from wrt_drake.task.wrt_library import wrt_set

    spec = load_object("box")
    geometry = object_geometry(spec)
    estimator = StateEstimator.for_object(geometry, refinement=WINDOW)
    start = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.3, 0.0, 0.4]))
    executor = GeometricExecutor(estimator.observation_model.sdf, start)
    belief, how = WINDOW.apply(concentrated_with_tail((0.0, 0.0, 0.0), (0.004, 0.004, np.deg2rad(2.0)),
                                                      tail=0.005))
    assert how.kind == "refined" and 0 < belief.remainder_mass <= 0.01
    first_window = belief.grid
    w_true = np.array([0.06, -0.04, 0.15])
    assert np.any(np.abs(w_true - np.asarray(first_window.center)) > np.asarray(first_window.half_extent))
    kinds = []
    wrts = [goal_wrt(spec), *[w for w in wrt_set(spec, geometry) if w.kind == "info"]]
    for _ in range(2):
        for wrt in wrts:
            belief, info = estimator.update(belief, executor.execute(wrt, belief.X_WO_map(), w_true))
            kinds.append(None if info.refined is None else info.refined.kind)
    assert "left" in kinds or "moved" in kinds
    error = np.abs(belief.map_pose() - w_true)
    assert error[0] < 0.01 and error[1] < 0.01 and error[2] < np.deg2rad(8.0)


def test_a_sweep_through_the_whole_window_leaves_it_for_the_coarse_grid():
    """Every window pose is swept through by the hand, most of the remainder's poses are not: each window
    pose keeps only the sweep's likelihood floor ``exp(-8)``, so the window's 0.995 falls below the remainder's
    unswept 0.005 and the belief leaves the window, onto the coarse grid, most of it off the swept band."""
    from wrt_drake.belief.estimator import StateEstimator
    from wrt_drake.objects.geometry import object_geometry
    from wrt_drake.objects.spec import load_object
    from wrt_drake.robot import hand_layout
    from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS, Aspect, Observation

    geometry = object_geometry(load_object("can"))
    estimator = StateEstimator.for_object(geometry, refinement=WINDOW)
    belief, _ = WINDOW.apply(concentrated_with_tail((0.0, 0.0, 0.0), (0.003, 0.003, np.deg2rad(2.0)), tail=0.005))
    # A sweep at can height straight through the window's centre, along y: every window pose's can is in it.
    R = poses.rotation_rpy(np.pi, 0.0, 0.0)
    path = np.stack([poses.transform(R, np.array([0.0, y, 0.16])) for y in np.linspace(-0.25, 0.25, 101)])
    q = np.zeros(hand_layout.NUM_JOINTS)
    arm = Aspect(ARM_ASPECT, path, np.repeat(q[None], len(path), axis=0), (), False)
    fingers = [Aspect(f, path[-1:], q[None], (), False) for f in FINGER_ASPECTS]
    posterior, info = estimator.update(belief, Observation("sweep", np.eye(4), (arm, *fingers), np.zeros(0)))
    assert info.refined is not None and info.refined.kind == "left"
    assert posterior.grid == HIGH and posterior.remainder is None and posterior.p.sum() == pytest.approx(1.0)
    # The swept band (|x| below the can's radius plus the hand's half width) holds little of it now.
    px = posterior.p.sum(axis=(1, 2))
    assert px[np.abs(HIGH.xs) < 0.03].sum() < 0.2
    # (its single most probable cell may still be the window's, folded into one coarse cell: the rest is
    # spread thinly over the grid)

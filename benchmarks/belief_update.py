"""One full belief update SE(b, a, o) on the paper's 31 x 31 x 25 grid, against a cell-by-cell reference.

The observation is real: the Drake station executes the can's goal WRT with the floating hand while the can
stands off its estimate (default 2 cm, -1.5 cm, 10 deg), giving the arm's swept path, three finger closings
and their contacts. The prior is the paper's high-uncertainty Gaussian (5 cm, 5 cm, 30 deg) on a grid of
+-3 sigma. The reference is a direct transcription of the same equations, one cell at a time: the
transition sums every source cell's stay/bump mixture over all target cells; the observation model
transforms every swept point into the object frame of every cell. Both posteriors must agree to 1e-6.

    python benchmarks/belief_update.py [--repeats 7] [--object can]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import HIGH_UNCERTAINTY, Belief, PoseGrid
from wrt_drake.belief.observation_model import unique_contacts
from wrt_drake.belief.transition import POSE_METRIC_M_PER_RAD, bump_targets
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task.observation import ARM_ASPECT


def station_observation(obj: str, offset) -> tuple:
    scenario = scenario_from_dict({"robot": "floating", "object": obj, "seed": 0,
                                   "true_pose": {"x_m": offset[0], "y_m": offset[1], "theta_deg": offset[2]}})
    runner = StationRunner(scenario)
    run = runner.execute(runner.station.goal_wrt(), runner.station.X_WO_nominal, lift=False)
    return runner.station.object_geometry, run.observation


def d_p_squared(w, W):
    """d_p(w, W)^2 with 1 cm of translation weighed like 0.1 rad of rotation."""
    dtheta = (W[:, 2] - w[2] + np.pi) % (2 * np.pi) - np.pi
    return (W[:, 0] - w[0]) ** 2 + (W[:, 1] - w[1]) ** 2 + (POSE_METRIC_M_PER_RAD * dtheta) ** 2


def reference_update(belief: Belief, observation, estimator: StateEstimator) -> np.ndarray:
    """SE(b, a, o), written out one cell at a time."""
    grid = belief.grid
    W = grid.poses().reshape(-1, 3)
    p = belief.p.ravel()
    model, bump = estimator.observation_model, estimator.bump
    config = model.config
    contacts = observation.contacts
    # Transition: sum_i Pr(w_j | w_i) b(w_i), Pr(. | w_i) the stay/bump mixture normalised over the grid.
    targets = bump_targets(grid, estimator.com_O, np.stack([c.p_W for c in contacts]),
                           np.stack([c.n_W for c in contacts]), bump).reshape(-1, 3)
    predicted = np.zeros_like(p)
    for i in range(len(W)):
        stay = np.exp(-0.5 * d_p_squared(W[i], W) / bump.sigma_stay ** 2)
        bumped = np.exp(-0.5 * d_p_squared(targets[i], W) / bump.sigma_bump ** 2)
        predicted += p[i] * ((1 - bump.p_bump) * stay / stay.sum() + bump.p_bump * bumped / bumped.sum())
    # Observation: log Pr(o | w_j) for every cell.
    # The same swept-path samples as the fast path (sampling is not what is being compared).
    sweeps = [model.swept_points(aspect, grid) for aspect in observation.aspects]
    unique = [(model.contact_patch(aspect, c), c) for aspect, c in unique_contacts(observation)]
    log_l = np.zeros(len(W))
    for j, (x, y, theta) in enumerate(W):
        c, s = np.cos(theta), np.sin(theta)
        R_OW = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        t = np.array([x, y, 0.0])
        for points in sweeps:
            if len(points) == 0:
                continue
            points_O = (points - t) @ R_OW.T
            depth = max(0.0, -float(model.sdf.distance(points_O).min()))
            depth = min(depth, config.depth_cap_sigmas * config.sigma_path)
            cost = 0.5 * (depth / config.sigma_path) ** 2
            if model.thin_cores is not None:  # the swept volume inside thin parts' cores, v_C per nat
                volume = model.thin_cores.contains(points_O).sum() * config.sweep_step_m ** 3
                cost += volume / config.thin_volume_per_nat_m3
            log_l[j] -= min(cost, 0.5 * config.depth_cap_sigmas ** 2)
        for patch, contact in unique:  # the patch point of least signed distance stands for the contact
            distance, normal_O = model.sdf.distance_and_normal((patch - t) @ R_OW.T)
            nearest = int(np.argmin(distance))
            normal_W = R_OW.T @ normal_O[nearest]
            distance = distance[nearest:nearest + 1]
            angle = np.arccos(np.clip(normal_W @ contact.n_W, -1.0, 1.0))
            tip = contact.kind == "fingertip_ft"
            sigma_l = config.fingertip_sigma_location if tip else config.pad_sigma_location
            sigma_n = config.fingertip_sigma_normal if tip else config.pad_sigma_normal
            log_l[j] -= 0.5 * (abs(distance[0]) / sigma_l) ** 2 + 0.5 * (angle / sigma_n) ** 2
    posterior = predicted * np.exp(log_l - log_l.max())
    return (posterior / posterior.sum()).reshape(grid.shape)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--object", default="can")
    parser.add_argument("--offset", nargs=3, type=float, default=(0.02, -0.015, 10.0),
                        metavar=("DX_M", "DY_M", "DTHETA_DEG"))
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    geometry, observation = station_observation(args.object, args.offset)
    contacts = [c.sensor for c in observation.contacts]
    print(f"observation: {args.object} goal WRT, true offset {args.offset}; contacts {contacts}; "
          f"arm path {len(observation.aspect(ARM_ASPECT).X_WH_path)} samples")
    estimator = StateEstimator.for_object(geometry)
    grid = PoseGrid.around((0.0, 0.0, 0.0), HIGH_UNCERTAINTY)
    prior = Belief.gaussian(grid, HIGH_UNCERTAINTY)
    fast, _ = estimator.update(prior, observation)            # JIT warm-up
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        fast, info = estimator.update(prior, observation)
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    reference = reference_update(prior, observation, estimator)
    reference_time = time.perf_counter() - start
    difference = float(np.abs(fast.p - reference).max())
    median = statistics.median(times)
    print(f"grid {grid.shape}, {grid.num_cells} cells; cells evaluated {info.active_cells}")
    print(f"fast update:      median {median * 1e3:.1f} ms (min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f}) "
          f"over {args.repeats}")
    print(f"reference update: {reference_time:.2f} s")
    print(f"speed-up: {reference_time / median:.0f}x; max |posterior difference| = {difference:.2e}")
    if difference > 1e-6:
        raise SystemExit("the fast and reference posteriors differ by more than 1e-6")


if __name__ == "__main__":
    main()

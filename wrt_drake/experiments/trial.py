"""One trial: build the scenario from a :class:`~wrt_drake.experiments.campaign.Trial`, run the episode in
Drake, return a plain-dict record (what one line of the results file holds).

The record (units SI, angles in the names' units):

- identity: ``trial_id``, ``object``, ``uncertainty``, ``strategy``, ``policy``, ``depth``, ``target_success``,
  ``robot``, ``index``, ``seed`` (the episode's), ``pose_seed``, ``motion_profile`` (the executor's
  ``execution.motion_profile``; a record without it ran with the baseline's motions);
- ``true_pose``: ``{x_m, y_m, theta_deg}``, drawn from the initial belief with ``pose_seed``;
- ``success`` (bool), ``status`` (the episode's: ``grasped``, ``unreachable``, ..., or ``error``),
  ``failure_reason`` (None on success; e.g. ``outside the goal region``, ``not held when lifted``,
  ``unreachable: ...``, or ``error: ExceptionType: message`` when the trial itself raised);
- ``actions``: actions executed; ``steps``: one record per decision
  (:meth:`~wrt_drake.systems.episode_step.EpisodeStep.to_record`: ``{step, wrt, kind, final, risk,
  map_pose: [x_m, y_m, theta_rad], reason, selection_time_s, grid_spacing: [m, m, rad] (the belief's cells),
  outcome?, true_pose_before, true_pose_after: [x_m, y_m, theta_rad] (the object around that action),
  predicted_risk?, search_value? (a lookahead search's prediction of the risk after the action, and its root
  value; :mod:`wrt_drake.experiments.prediction`),

  contacts: [{aspect, sensor, p_W, n_W}, ...] (what the estimator was given for that action; absent in
  records older than it)}``);
- ``grasp_error`` (``dx, dy`` m, ``dtheta`` rad, ``dz`` m, ``tilt`` rad, or None), ``in_goal_region``,
  ``lifted``, ``notes``;
- ``wall_time_s``: the whole trial's wall time (s), ``host``, ``pid``, ``finished_at`` (UTC, ISO 8601);
- ``code``: what ran it, ``{version, commit}``: the package's version and, from a git checkout, the commit
  (with ``+dirty`` when tracked files differ from it; None outside git), so a folder whose records were
  made by several commits (a resumed campaign) says which made which.
- through the bus only (absent on the direct path): ``through_lcm`` (true), ``world`` (its name) and
  ``world_draw`` (:meth:`~wrt_drake.hardware.world.WorldDraw.to_record`: ``contact_model``, ``friction_scale``,
  ``mass_scale``, ``sensor_noise_scale``, ``status_latency_s``, ``status_delay_ticks``), the world the simulated
  robot ran in.

An exception inside a trial becomes a failed record with ``status = "error"``, so one bad trial does not
stop a campaign; bad campaign *input* is refused earlier, by :meth:`Campaign.validated`.
"""

from __future__ import annotations

import functools
import os
import socket
import subprocess
import time
import traceback
from pathlib import Path

import numpy as np

from wrt_drake import resources
from wrt_drake.experiments.campaign import DEFAULT_DEPTH, Trial
from wrt_drake.scenario import BeliefConfig, ExecutionConfig, PlanarPose, Scenario


def as_trial(trial) -> Trial:
    return trial if isinstance(trial, Trial) else Trial.from_dict(trial)


def base_scenario(trial: Trial) -> Scenario:
    """The trial's scenario before its true pose is drawn: default station, the trial's robot, object,
    initial uncertainty, seed and motion profile, nominal pose at the origin."""
    return Scenario(robot=trial.robot, object=trial.object, seed=trial.seed,
                    belief=BeliefConfig(uncertainty=trial.uncertainty),
                    execution=ExecutionConfig(motion_profile=trial.motion_profile))


def draw_true_pose(scenario: Scenario, pose_seed: int) -> np.ndarray:
    """A true pose (x m, y m, theta rad) drawn from the scenario's initial belief with ``pose_seed``, the same
    way :func:`wrt_drake.systems.closed_loop.sample_true_pose` draws one."""
    from wrt_drake.belief.grid import initial_belief

    prior = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                           scenario.belief.num_sigma)
    return prior.sample(np.random.default_rng(pose_seed))


def build_scenario(trial) -> Scenario:
    """The trial's scenario with its true pose set (see :func:`draw_true_pose`)."""
    trial = as_trial(trial)
    scenario = base_scenario(trial)
    return scenario.with_changes(true_pose=PlanarPose.from_vector(draw_true_pose(scenario, trial.pose_seed)))


def pose_dict(w) -> dict:
    return {"x_m": float(w[0]), "y_m": float(w[1]), "theta_deg": float(np.rad2deg(w[2]))}


def plain(value):
    """numpy scalars and arrays -> Python numbers and lists, recursively (for JSON)."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def identity_fields(trial: Trial) -> dict:
    """The record's identity part (see the module docstring)."""
    return trial.to_dict() | {"policy": trial.policy, "depth": trial.depth}


@functools.lru_cache(maxsize=1)
def code_version() -> dict:
    """``{version, commit}`` of the code this process runs (see the module docstring); asked of git once."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        package = version("wrt-drake")
    except PackageNotFoundError:
        package = None
    checkout = resources.source_checkout()      # None for an installed wheel, even inside a checkout's venv
    return {"version": package, "commit": git_commit(checkout) if checkout else None}


def git_commit(root: Path) -> str | None:
    """The commit checked out at ``root``, ``+dirty`` if tracked files differ from it; None if ``root`` is not
    in a git checkout (or git is missing)."""
    def git(*args):
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10,
                              check=True).stdout.strip()
    try:
        commit = git("rev-parse", "HEAD")
        return commit + "+dirty" if git("status", "--porcelain", "--untracked-files=no") else commit
    except (OSError, subprocess.SubprocessError):
        return None


def finish(record: dict, start: float) -> dict:
    record.update(wall_time_s=time.perf_counter() - start, host=socket.gethostname(), pid=os.getpid(),
                  finished_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), code=code_version())
    return plain(record)


def error_record(trial, error: BaseException | str, start: float | None = None) -> dict:
    """A failed record for a trial that raised (or whose worker died): ``failure_reason = "error: ..."``."""
    trial = as_trial(trial)
    message = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    record = identity_fields(trial) | {
        "success": False, "status": "error", "failure_reason": f"error: {message}", "actions": 0, "steps": [],
        "grasp_error": None, "in_goal_region": False, "lifted": False, "notes": []}
    if isinstance(error, BaseException):
        record["traceback"] = "".join(traceback.format_exception(error))[-4000:]
    return finish(record, time.perf_counter() if start is None else start)


def failure_reason(episode) -> str | None:
    """Why an episode failed, in a few words (None when it succeeded)."""
    if episode.success:
        return None
    run = episode.final_run
    if run is None:
        detail = "; ".join(episode.notes)
        return f"{episode.status}: {detail}" if detail else f"{episode.status}: no final grasp was executed"
    if run.status != "done":
        return f"{run.status}: {run.message}" if run.message else run.status
    if not run.in_goal_region:
        return "outside the goal region"
    if not run.lifted:
        return "not held when lifted"
    return episode.status


def trial_world(trial: Trial):
    """The :class:`~wrt_drake.hardware.world.WorldDraw` of a trial through the bus, from its episode seed."""
    from wrt_drake.hardware.world import world

    return world(trial.world).draw(trial.seed)


def loopback_url() -> str:
    """This process's in-process bus for trials through the hardware interface (one per worker)."""
    return f"memq://wrt_drake_trial_{os.getpid()}"


def run_episode_through_lcm(scenario: Scenario, trial: Trial, draw):
    """The trial's episode with the controller on the hardware interface and the simulated robot, in ``draw``'s
    world, behind a fresh in-process bus (:class:`~wrt_drake.hardware.loopback.Loopback`, closed afterwards)."""
    from wrt_drake.hardware.loopback import Loopback
    from wrt_drake.systems.closed_loop import run_episode

    bus = Loopback(loopback_url())
    try:
        return run_episode(scenario.with_changes(hardware=True, lcm_url=bus.url), trial.policy,
                           target_success=trial.target_success, depth=trial.depth or DEFAULT_DEPTH,
                           make_station=functools.partial(bus.station, world=draw))
    finally:
        bus.close()


def run_trial(trial) -> dict:
    """Run one trial (a :class:`Trial` or its dict) in Drake, directly or through the bus, and return its record."""
    start = time.perf_counter()
    trial = as_trial(trial)
    path_fields = {}
    try:
        scenario = build_scenario(trial)
        if trial.through_lcm:
            draw = trial_world(trial)
            path_fields = {"world_draw": draw.to_record(scenario.plant.time_step)}
            episode = run_episode_through_lcm(scenario, trial, draw)
        else:
            from wrt_drake.systems.closed_loop import run_episode

            episode = run_episode(scenario, trial.policy, target_success=trial.target_success,
                                  depth=trial.depth or DEFAULT_DEPTH)
    except Exception as error:  # one bad trial must not stop the campaign: record it and go on
        return error_record(trial, error, start) | path_fields
    run = episode.final_run
    record = identity_fields(trial) | path_fields | {
        "true_pose": pose_dict(scenario.true_planar_pose()),
        "success": bool(episode.success),
        "status": episode.status,
        "failure_reason": failure_reason(episode),
        "actions": int(episode.actions),
        "steps": [step.to_record() for step in episode.steps],
        "grasp_error": None if run is None or run.grasp_error is None else run.grasp_error.to_dict(),
        "in_goal_region": bool(run is not None and run.in_goal_region),
        "lifted": bool(run is not None and run.lifted),
        "notes": list(episode.notes),
        "episode_wall_time_s": float(episode.wall_time_s),
    }
    return finish(record, start)

"""A cheap stand-in trial that exercises the campaign machinery without Drake.

:func:`stand_in_trial` draws the trial's true pose exactly as a real trial does (so pose bookkeeping is
real), waits ``duration_s``, and decides success from the trial's seed: ``success`` is true when the first
uniform draw of ``numpy.random.default_rng(seed)`` is below ``success_rate``. Its record has the shape of a
real one (one goal step with a risk and a selection time). The tests of resume, crash recovery, the
executors and the figures use it (``run_campaign(..., trial_fn=stand_in_trial)``); its records say
``"stand-in trial"`` in their notes.

``attempts_dir``: if given, every attempt first leaves a file ``<hash>.<pid>.<ns>`` there (so a test can
count how often a trial was started); ``die_once``: trial ids whose first attempt kills its own worker
process (``os._exit``), as a crashed or killed worker would.
"""

from __future__ import annotations

import hashlib
import os
import time
from pathlib import Path

import numpy as np

from wrt_drake.experiments.trial import as_trial, build_scenario, finish, identity_fields, pose_dict
from wrt_drake.systems.episode_step import EpisodeStep


def attempt_stem(trial_id: str) -> str:
    """The file-name stem of a trial's attempt markers."""
    return hashlib.sha256(trial_id.encode()).hexdigest()[:16]


def stand_in_trial(trial, duration_s: float = 0.0, success_rate: float = 0.7, attempts_dir=None,
                   die_once=()) -> dict:
    """A record for ``trial`` without simulating it (see the module docstring)."""
    start = time.perf_counter()
    trial = as_trial(trial)
    if attempts_dir is not None:
        stem = attempt_stem(trial.trial_id)
        first = not any(Path(attempts_dir).glob(f"{stem}.*"))
        (Path(attempts_dir) / f"{stem}.{os.getpid()}.{time.time_ns()}").write_text(trial.trial_id)
        if first and trial.trial_id in die_once:
            os._exit(1)
    scenario = build_scenario(trial)
    time.sleep(duration_s)
    draw = float(np.random.default_rng(trial.seed).random())
    success = draw < success_rate
    record = identity_fields(trial) | {
        "true_pose": pose_dict(scenario.true_planar_pose()), "success": success,
        "status": "grasped",      # as a real episode's: the final grasp was executed (success says how it went)
        "failure_reason": None if success else "outside the goal region", "actions": 1,
        "steps": [EpisodeStep(step=0, wrt="goal", kind="goal", final=True, risk=draw, map_pose=[0.0, 0.0, 0.0],
                              reason="stand-in", selection_time_s=1e-3 * (trial.depth or 0.5)).to_record()],
        "grasp_error": None, "in_goal_region": success, "lifted": success, "notes": ["stand-in trial"]}
    return finish(record, start)


def worker_threads(trial) -> dict:
    """``{"trial_id", "pid", "numba_threads"}`` of the worker that ran ``trial``: what the executors' tests
    check a pool worker's set-up with."""
    import numba

    return {"trial_id": as_trial(trial).trial_id, "pid": os.getpid(), "numba_threads": numba.get_num_threads()}

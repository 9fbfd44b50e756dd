"""Campaigns on a real Dask distributed cluster (LocalCluster on loopback, two worker processes).

The trials are the cheap stand-in (:mod:`wrt_drake.experiments.stand_in`); one worker is killed with SIGKILL
while it runs a trial: the scheduler reruns its trials elsewhere and every trial is recorded exactly once.
"""

import functools
import json
import os
import signal
import time

import distributed
import pytest

from wrt_drake.experiments.campaign import Campaign
from wrt_drake.experiments.executors import DaskCluster
from wrt_drake.experiments.results import read_results, results_path
from wrt_drake.experiments.runner import run_campaign
from wrt_drake.experiments.stand_in import attempt_stem, stand_in_trial

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("process_pools")]     # as the local pools' tests


CAMPAIGN = Campaign(objects=("can", "box"), uncertainties=("low",), strategies=("open-loop", "rrg-goal"), trials=5,
                    seed=11)


@pytest.fixture()
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=50) as local:
        yield local


def test_a_dask_campaign_survives_a_killed_worker_without_losing_or_repeating_a_trial(tmp_path, cluster):
    out, attempts = tmp_path / "run", tmp_path / "attempts"
    attempts.mkdir()
    trial_fn = functools.partial(stand_in_trial, duration_s=0.5, attempts_dir=str(attempts))
    killed = {}
    recorded = set()

    def kill_a_busy_worker(record):
        recorded.add(attempt_stem(record["trial_id"]))
        if killed or len(recorded) < 2:
            return
        time.sleep(0.15)   # the worker that just finished has started its next trial
        # The attempt files name the process running each trial: kill the one running an unrecorded trial.
        running = [p for p in attempts.iterdir() if p.name.split(".")[0] not in recorded]
        assert running, "no worker is running a trial"
        pid = int(max(running, key=lambda p: int(p.name.split(".")[2])).name.split(".")[1])
        os.kill(pid, signal.SIGKILL)
        killed.update(pid=pid)

    outcome = run_campaign(CAMPAIGN, out, executor=DaskCluster(cluster.scheduler_address), trial_fn=trial_fn,
                           on_record=kill_a_busy_worker)
    assert killed, "no worker was killed"
    lines = [json.loads(line) for line in results_path(out).read_text().splitlines()]
    assert outcome.complete and not outcome.interrupted
    assert outcome.errors == 0, [r['failure_reason'] for r in lines if r['status'] == 'error']
    expected = sorted(t.trial_id for t in CAMPAIGN.expand())
    assert sorted(r["trial_id"] for r in lines) == expected            # each trial exactly once
    assert read_results(results_path(out)).bad_lines == []
    # The trial the killed worker was running was started again on a live worker, and recorded once.
    rerun = [t for t in expected if len(list(attempts.glob(f"{attempt_stem(t)}.*"))) >= 2]
    assert rerun, "no trial was rerun"
    pids_of = {t: {p.name.split(".")[1] for p in attempts.glob(f"{attempt_stem(t)}.*")} for t in rerun}
    assert any(str(killed["pid"]) in pids for pids in pids_of.values())
    assert all(r["pid"] != killed["pid"] for r in lines if r["trial_id"] in rerun)

"""Run a campaign into a folder: resume, record each finished trial at once, show progress, stop cleanly.

:func:`run_campaign` validates the campaign (bad input fails here, before anything is written), takes the
folder's campaign lock, writes the manifest (or, with ``resume``, checks it), skips the trials already
recorded, hands the rest to an executor and appends every record the moment it comes back. Only this
process writes the results file, and it never writes a trial id twice. Ctrl-C stops submitting, stops the
workers and returns with ``interrupted`` set; what was recorded stays recorded.
"""

from __future__ import annotations

import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from wrt_drake.experiments.campaign import PATH_DEFAULTS, Campaign
from wrt_drake.experiments.results import (ResultsError, append_record, campaign_lock, check_manifest,
                                           manifest_path, read_results, results_path, write_manifest)
from wrt_drake.experiments.trial import run_trial


@dataclass
class CampaignOutcome:
    """How a :func:`run_campaign` call ended: ``total`` trials in the campaign, ``recorded_before`` already in
    the file when it started, ``recorded_now`` appended by this call, ``successes`` and ``errors`` among all
    recorded, whether it was ``interrupted``, and the problems found in the results file."""

    total: int
    recorded_before: int
    recorded_now: int = 0
    successes: int = 0
    errors: int = 0
    interrupted: bool = False
    problems: list = field(default_factory=list)
    results_file: Path | None = None

    @property
    def recorded(self) -> int:
        return self.recorded_before + self.recorded_now

    @property
    def complete(self) -> bool:
        return self.recorded >= self.total


def record_path(record: dict) -> tuple[bool, str]:
    """``(through_lcm, world)`` of a record; absent fields mean the direct path in the nominal world."""
    return bool(record.get("through_lcm", PATH_DEFAULTS["through_lcm"])), record.get("world", PATH_DEFAULTS["world"])


def check_paths(path: Path, records: list, campaign: Campaign) -> None:
    """Raise :class:`ResultsError` if a record ran on another path or world than ``campaign`` (a trial's id does
    not name them, so such records would silently mix worlds)."""
    wanted = (campaign.through_lcm, campaign.world)
    other = [record for record in records if record_path(record) != wanted]
    if other:
        through_lcm, world = record_path(other[0])
        raise ResultsError(f"{path}: {len(other)} record(s) ran on another path than this campaign's "
                           f"(e.g. {other[0]['trial_id']}: through_lcm {through_lcm}, world {world}; the campaign: "
                           f"through_lcm {wanted[0]}, world {wanted[1]}); a folder holds one world, use another --out")


def _append_uninterrupted(path: Path, record: dict) -> None:
    """Append with SIGINT held back, so Ctrl-C can land before or after a record but never inside one."""
    mask = hasattr(signal, "pthread_sigmask")
    if mask:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        append_record(path, record)
    finally:
        if mask:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def run_campaign(campaign: Campaign, out_dir, *, resume: bool = False, executor=None,
                 trial_fn: Callable[[dict], dict] = run_trial, progress: bool | None = None,
                 on_record: Callable[[dict], None] | None = None, log=None) -> CampaignOutcome:
    """Run (or, with ``resume``, continue) ``campaign`` into ``out_dir`` (see the module docstring).

    ``executor``: a :class:`~wrt_drake.experiments.executors.LocalPool` (default) or ``DaskCluster``;
    ``trial_fn``: the function that runs one trial dict (default :func:`run_trial`; must be picklable);
    ``progress``: show a tqdm bar (None: only when stderr is a terminal); ``on_record(record)``: called after
    each record is safely written; ``log``: where messages go (default stderr).
    """
    from tqdm import tqdm

    from wrt_drake.experiments.executors import LocalPool

    log = log or (lambda message: print(message, file=sys.stderr))
    campaign = campaign.validated()
    trials = campaign.expand()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = results_path(out)
    with campaign_lock(out):
        existing = read_results(path)
        if manifest_path(out).exists() or path.exists():
            if not resume:
                raise ResultsError(f"{out}: already holds a campaign ({len(existing.records)} trial(s) recorded); "
                                   f"pass --resume to continue it, or choose another --out")
            check_manifest(out, campaign)
        else:
            write_manifest(out, campaign)
        wanted = {trial.trial_id for trial in trials}
        problems = existing.problems()
        foreign = sorted(existing.ids - wanted)
        if foreign:
            problems.append(f"{len(foreign)} record(s) name trials outside this campaign (e.g. {foreign[0]}); ignored")
        recorded = existing.ids & wanted
        mine = [record for record in existing.records if record["trial_id"] in wanted]
        check_paths(path, mine, campaign)
        outcome = CampaignOutcome(total=len(trials), recorded_before=len(recorded), problems=problems,
                                  successes=sum(bool(r.get("success")) for r in mine),
                                  errors=sum(r.get("status") == "error" for r in mine), results_file=path)
        for problem in problems:
            log(f"{path.name}: {problem}")
        todo = [trial.to_dict() for trial in trials if trial.trial_id not in recorded]
        if not todo:
            return outcome
        executor = executor or LocalPool()
        bar = tqdm(total=len(trials), initial=len(recorded), unit="trial", desc="trials", file=sys.stderr,
                   disable=(not sys.stderr.isatty()) if progress is None else not progress, dynamic_ncols=True,
                   smoothing=0.05)

        def show():
            done = outcome.recorded
            rate = f"{100.0 * outcome.successes / done:.0f}%" if done else "-"
            bar.set_postfix_str(f"success {outcome.successes}/{done} = {rate}"
                                + (f", errors {outcome.errors}" if outcome.errors else ""), refresh=False)

        show()
        stream = executor.run(todo, trial_fn)
        try:
            for record in stream:
                trial_id = record.get("trial_id")
                if trial_id not in wanted or trial_id in recorded:
                    continue   # a rerun's second result: the trial is already recorded
                _append_uninterrupted(path, record)
                recorded.add(trial_id)
                outcome.recorded_now += 1
                outcome.successes += bool(record.get("success"))
                outcome.errors += record.get("status") == "error"
                show()
                bar.update(1)
                if on_record is not None:
                    on_record(record)
        except KeyboardInterrupt:
            outcome.interrupted = True
        finally:
            try:
                stream.close()   # stop submitting, cancel the queue, stop the workers
            except KeyboardInterrupt:
                outcome.interrupted = True
            bar.close()
        return outcome

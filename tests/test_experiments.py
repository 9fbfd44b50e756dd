"""Experiment campaigns: trial expansion and seeds, the results file, resume, crashes, figures, the CLI.

Most mechanics tests run the cheap stand-in trial (:mod:`wrt_drake.experiments.stand_in`, a real function
that draws the true pose like a real trial but does not simulate); the crash-and-resume test and the quick
campaign run real Drake episodes through the command line.
"""

import collections
import functools
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import binom

from wrt_drake.cli import main as cli_main
from wrt_drake.experiments.campaign import Campaign, CampaignError, Strategy
from wrt_drake.experiments.executors import LocalPool
from wrt_drake.experiments.figures import make_figures
from wrt_drake.experiments.results import (ResultsError, append_record, read_results, results_path)
from wrt_drake.experiments.runner import run_campaign
from wrt_drake.experiments.stand_in import attempt_stem, stand_in_trial, worker_threads
from wrt_drake.experiments.stats import clopper_pearson
from wrt_drake.experiments.trial import build_scenario, run_trial
from wrt_drake.experiments.trial_table import COLUMNS, read_trial_table, write_trial_table

#: The tests that start a pool of two or more worker processes (or a campaign command that does) run one after
#: another on one xdist worker: side by side they would put six processes on two cores.
POOLS_IN_TURN = pytest.mark.xdist_group("process_pools")

SMALL = Campaign(objects=("can", "box"), uncertainties=("low", "high"), strategies=("open-loop", "rrg-info:1"),
                 trials=3, seed=0)


def _lines(path: Path) -> list[bytes]:
    return [line for line in Path(path).read_bytes().split(b"\n") if line]


def _ids_in_file(path: Path) -> list[str]:
    """Every trial id that appears in a parseable line (duplicates kept, to count them)."""
    ids = []
    for line in _lines(path):
        try:
            ids.append(json.loads(line)["trial_id"])
        except (json.JSONDecodeError, KeyError):
            pass
    return ids


def _attempts(folder: Path, trial_id: str) -> int:
    return len(list(Path(folder).glob(f"{attempt_stem(trial_id)}.*")))


# ---- campaign spec and trial expansion -------------------------------------------------------------------

def test_expansion_is_deterministic_with_stable_identity_keyed_seeds():
    trials = SMALL.expand()
    assert len(trials) == 2 * 2 * 2 * 3
    assert trials == SMALL.expand()
    assert len({t.trial_id for t in trials}) == len(trials)
    assert len({t.seed for t in trials}) == len(trials)
    # Pinned values: the seeds come from SHA-256 and SeedSequence, not from Python's per-process hash.
    first = trials[0]
    assert first.trial_id == "can/low/open-loop/t0.9/floating/0"
    by_id = {t.trial_id: t for t in trials}
    assert by_id["can/low/rrg-info:1/t0.9/floating/0"].pose_seed == 1382823740
    assert by_id["can/low/rrg-info:1/t0.9/floating/0"].seed == 279064288
    # A trial's seeds depend on its identity only: a bigger campaign holds the same trials with the same seeds.
    bigger = Campaign(objects=("cup", "can", "box"), uncertainties=("high", "low"),
                      strategies=("rrg-goal", "open-loop", "rrg-info:1"), trials=5, seed=0).expand()
    bigger_by_id = {t.trial_id: t for t in bigger}
    assert all(bigger_by_id[t.trial_id] == t for t in trials)
    # Trial index outermost: an interrupted campaign has every cell about equally filled.
    assert [t.index for t in trials] == sorted(t.index for t in trials)
    # Another campaign seed gives other seeds.
    other = {t.trial_id: t for t in Campaign(**{**SMALL.to_dict(), "seed": 1}).expand()}
    assert all(other[i].seed != t.seed and other[i].pose_seed != t.pose_seed for i, t in by_id.items())


def test_the_same_trial_index_gets_the_same_true_pose_for_every_strategy_and_target():
    campaign = Campaign(objects=("box",), uncertainties=("high",), strategies=("rrg-goal", "rrg-info:1", "rrg-info:2"),
                        trials=4, target_successes=(0.5, 0.9), seed=3)
    poses = {}
    for trial in campaign.expand():
        poses.setdefault(trial.index, set()).add(tuple(build_scenario(trial).true_planar_pose()))
    assert all(len(p) == 1 for p in poses.values())                      # one pose per index
    assert len({next(iter(p)) for p in poses.values()}) == 4              # a different pose per index
    # Drawn from the high-uncertainty prior (5 cm, 5 cm, 30 deg): within its +-3 sigma grid, not all at the centre.
    drawn = np.array([next(iter(p)) for p in poses.values()])
    assert np.all(np.abs(drawn[:, :2]) <= 0.15 + 1e-9) and np.abs(drawn[:, :2]).max() > 0.005


def test_strategy_names_and_bad_campaigns_are_explained():
    assert Strategy.parse("rrg-info").name == "rrg-info:2"
    assert Strategy.parse("rrg-info-entropy:1") == Strategy("rrg-info-entropy", 1)
    assert Strategy.parse("open-loop").depth is None
    for bad, words in [("rrg-goal:2", "takes no depth"), ("rrg-info:x", ">= 1"), ("greedy", "unknown strategy")]:
        with pytest.raises(CampaignError, match=words):
            Strategy.parse(bad)
    with pytest.raises(CampaignError, match="unknown object 'mug'.*available: box"):
        Campaign(objects=("mug",)).validated()
    with pytest.raises(CampaignError, match="listed twice"):
        Campaign(objects=("can",), strategies=("rrg-info", "rrg-info:2")).validated()
    with pytest.raises(CampaignError, match="not a probability"):
        Campaign(objects=("can",), target_successes=(90,)).validated()


@pytest.mark.parametrize("option, value, words", [("--objects", "mug", "unknown object 'mug'"),
                                                  ("--strategies", "rrg-infp:2", "unknown strategy 'rrg-infp:2'")])
def test_bad_input_fails_up_front_and_writes_nothing(tmp_path, capsys, option, value, words):
    out = tmp_path / "campaign"
    assert cli_main(["experiment", "--out", str(out), "--objects", "can", option, value, "--trials", "1"]) == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


# ---- the results file ----------------------------------------------------------------------------------------

def test_a_torn_trailing_line_is_reported_and_the_next_record_starts_a_fresh_line(tmp_path):
    path = tmp_path / "results.jsonl"
    append_record(path, {"trial_id": "a", "success": True, "risk": float("nan")})
    append_record(path, {"trial_id": "b", "success": False})
    with open(path, "ab") as handle:           # a writer killed in the middle of its line
        handle.write(b'{"trial_id": "c", "succ')
    read = read_results(path)
    assert [r["trial_id"] for r in read.records] == ["a", "b"]
    assert read.records[0]["risk"] is None     # NaN is stored as null (JSON has no NaN)
    assert read.bad_lines == [(3, "torn trailing line (a write was interrupted)")]
    append_record(path, {"trial_id": "c", "success": True})
    read = read_results(path)
    assert [r["trial_id"] for r in read.records] == ["a", "b", "c"]
    assert read.bad_lines == [(3, "not valid JSON")]
    assert path.read_bytes().endswith(b"\n")


def test_concurrent_appends_never_interleave(tmp_path):
    path = tmp_path / "results.jsonl"
    records = [{"trial_id": f"t{i}", "payload": "x" * 50_000 + str(i)} for i in range(120)]
    with ProcessPoolExecutor(4) as pool:
        list(pool.map(append_record, [path] * len(records), records))
    read = read_results(path)
    assert read.bad_lines == [] and read.duplicates == []
    assert sorted(r["trial_id"] for r in read.records) == sorted(r["trial_id"] for r in records)
    assert all(r["payload"].endswith(r["trial_id"][1:]) for r in read.records)


# ---- resume, manifest, crashes (stand-in trials) -----------------------------------------------------------

class _StopAfter:
    """on_record callback: Ctrl-C (KeyboardInterrupt) once ``count`` records are written."""

    def __init__(self, count):
        self.count, self.seen = count, 0

    def __call__(self, record):
        self.seen += 1
        if self.seen == self.count:
            raise KeyboardInterrupt


@POOLS_IN_TURN
def test_interrupt_then_resume_records_every_trial_exactly_once(tmp_path):
    out, attempts = tmp_path / "run", tmp_path / "attempts"
    attempts.mkdir()
    trial_fn = functools.partial(stand_in_trial, duration_s=0.05, attempts_dir=str(attempts))
    outcome = run_campaign(SMALL, out, executor=LocalPool(2), trial_fn=trial_fn, on_record=_StopAfter(5))
    assert outcome.interrupted and outcome.recorded == 5
    before = _lines(results_path(out))
    assert len(before) == 5
    with pytest.raises(ResultsError, match="pass --resume"):
        run_campaign(SMALL, out, executor=LocalPool(2), trial_fn=trial_fn)
    assert _lines(results_path(out)) == before
    outcome = run_campaign(SMALL, out, resume=True, executor=LocalPool(2), trial_fn=trial_fn)
    assert not outcome.interrupted and outcome.recorded_before == 5 and outcome.recorded_now == 19
    after = _lines(results_path(out))
    assert after[:5] == before                                     # recorded lines untouched
    ids = _ids_in_file(results_path(out))
    assert sorted(ids) == sorted(t.trial_id for t in SMALL.expand())   # each trial exactly once
    for line in before:                                            # a recorded trial never ran again
        assert _attempts(attempts, json.loads(line)["trial_id"]) == 1
    # Resuming a finished campaign runs nothing and changes nothing.
    again = run_campaign(SMALL, out, resume=True, executor=LocalPool(2), trial_fn=trial_fn)
    assert again.recorded_now == 0 and _lines(results_path(out)) == after


def test_resume_with_a_different_campaign_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    run_campaign(SMALL, out, executor=LocalPool(1), trial_fn=stand_in_trial)
    before = results_path(out).read_bytes()
    changed = Campaign(**{**SMALL.to_dict(), "trials": 4, "strategies": ("open-loop",)})
    with pytest.raises(ResultsError) as refused:
        run_campaign(changed, out, resume=True, executor=LocalPool(1), trial_fn=stand_in_trial)
    message = str(refused.value)
    assert "--resume refused" in message and "trials: recorded 3, now 4" in message and "strategies:" in message
    # Through the command line: exit status 2, the message, and the results untouched.
    assert cli_main(["experiment", "--out", str(out), "--resume", "--objects", "can", "--no-progress"]) == 2
    assert "objects: recorded ['can', 'box'], now ['can']" in capsys.readouterr().err
    assert results_path(out).read_bytes() == before


@POOLS_IN_TURN
def test_a_worker_that_dies_mid_trial_loses_nothing_and_its_trial_is_rerun(tmp_path):
    out, attempts = tmp_path / "run", tmp_path / "attempts"
    attempts.mkdir()
    victims = ("box/low/rrg-info:1/t0.9/floating/0", "can/high/open-loop/t0.9/floating/2")
    trial_fn = functools.partial(stand_in_trial, duration_s=0.05, attempts_dir=str(attempts), die_once=victims)
    outcome = run_campaign(SMALL, out, executor=LocalPool(2), trial_fn=trial_fn)
    assert outcome.complete and outcome.errors == 0
    assert sorted(_ids_in_file(results_path(out))) == sorted(t.trial_id for t in SMALL.expand())
    for victim in victims:
        assert _attempts(attempts, victim) == 2


@POOLS_IN_TURN
def test_pool_workers_share_the_cores_among_numba_threads():
    """One worker per core: each runs numba's parallel loops on one thread (numba's own default is a thread
    per core, which would run cores x cores threads on the cores)."""
    from wrt_drake.experiments.executors import available_cores

    cores = available_cores()
    trials = [t.to_dict() for t in SMALL.expand()[:2 * cores]]
    reports = list(LocalPool(cores).run(trials, worker_threads))
    assert sorted(r["trial_id"] for r in reports) == sorted(t["trial_id"] for t in trials)
    assert len({r["pid"] for r in reports}) <= cores
    assert all(r["numba_threads"] == 1 for r in reports)


def test_an_exception_inside_a_trial_is_recorded_as_an_error(tmp_path):
    trial = Campaign(objects=("can",), strategies=("open-loop",), trials=1).expand()[0].to_dict()
    record = run_trial(trial | {"object": "no_such_object"})     # e.g. an object file removed mid-campaign
    assert record["success"] is False and record["status"] == "error" and record["actions"] == 0
    assert record["failure_reason"].startswith("error: UnknownObjectError") and "no_such_object" in record["failure_reason"]
    assert record["trial_id"] == "no_such_object/low/open-loop/t0.9/floating/0" and "traceback" in record


def test_a_record_names_the_commit_that_made_it(tmp_path):
    """Every record carries the package version and the git commit of the checkout (+dirty when tracked files
    were changed), so a campaign resumed across commits says which commit ran which trial."""
    from wrt_drake.experiments.trial import git_commit

    trial = Campaign(objects=("can",), strategies=("open-loop",), trials=1).expand()[0].to_dict()
    record = run_trial(trial | {"object": "no_such_object"})      # an error record: cheap, and also stamped
    root = Path(__file__).resolve().parents[1]
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    expected = head.stdout.strip() if head.returncode == 0 else None
    commit = record["code"]["commit"]
    assert (commit.split("+")[0] if commit else None) == expected and record["code"]["version"]
    # A repository of its own: clean, then with a tracked file changed, then not a repository at all.
    repo = tmp_path / "repo"
    repo.mkdir()
    def git(*args):
        subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)
    git("init", "-q")
    (repo / "a.txt").write_text("one")
    git("add", "a.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    first = git_commit(repo)
    assert len(first) == 40 and "+" not in first
    (repo / "a.txt").write_text("two")
    assert git_commit(repo) == first + "+dirty"
    (repo / "b.txt").write_text("untracked files do not count")
    git("checkout", "-q", "a.txt")
    assert git_commit(repo) == first
    assert git_commit(tmp_path / "not_a_repo") is None


# ---- episode steps: the dataclass and its record ---------------------------------------------------------------

def _step_record(step, **fields) -> dict:
    """A complete step record (the required keys), with ``fields`` changed or added."""
    return {"step": step, "wrt": "goal", "kind": "goal", "final": False, "risk": 0.5, "map_pose": [0.0, 0.0, 0.0],
            "reason": "test"} | fields


def test_a_step_record_has_the_documented_keys_in_order_and_leaves_out_what_is_absent():
    from wrt_drake.systems.episode_step import EpisodeStep

    full = EpisodeStep(step=3, wrt="end_touch_minus_x", kind="info", final=True, risk=0.25, in_place=True,
                       map_pose=[0.01, -0.02, 0.3], reason="least risk", selection_time_s=0.125,
                       grid_spacing=[0.005, 0.005, 0.05], outcome="unreachable", message="no IK solution",
                       true_pose_before=[0.0, 0.0, 0.1], true_pose_after=[0.001, 0.0, 0.1])
    record = full.to_record()
    assert list(record) == ["step", "wrt", "kind", "final", "risk", "in_place", "map_pose", "reason",
                            "selection_time_s", "grid_spacing", "outcome", "message", "true_pose_before",
                            "true_pose_after"]
    assert record["risk"] == 0.25 and record["in_place"] is True and record["message"] == "no IK solution"
    # A probe that completed, not in place, from a record older than the selection time: only what it has.
    probe = EpisodeStep(step=0, wrt="goal", kind="goal", final=False, risk=0.75, map_pose=[0.0, 0.0, 0.0],
                        reason="r", grid_spacing=[0.01, 0.01, 0.1], outcome="")
    assert list(probe.to_record()) == ["step", "wrt", "kind", "final", "risk", "map_pose", "reason", "grid_spacing",
                                       "outcome"]
    # Through JSON and back, exactly.
    for step in (full, probe):
        text = json.dumps(step.to_record())
        assert EpisodeStep.from_record(json.loads(text)) == step
        assert json.dumps(EpisodeStep.from_record(json.loads(text)).to_record()) == text
    assert EpisodeStep.from_record(_step_record(0, outcome="unreachable")).executed is False
    assert EpisodeStep.from_record(_step_record(0)).executed is True


def test_a_bad_step_record_is_refused_naming_the_key():
    from wrt_drake.systems.episode_step import EpisodeStep

    without_risk = _step_record(0)
    del without_risk["risk"]
    with pytest.raises(ValueError, match=r"not an episode step record \(missing risk\)"):
        EpisodeStep.from_record(without_risk)
    with pytest.raises(ValueError, match=r"\(unknown colour\)"):
        EpisodeStep.from_record(_step_record(0, colour="red"))


# ---- figures --------------------------------------------------------------------------------------------------

def _exact_interval(k, n, confidence=0.90):
    """Clopper-Pearson from its definition, by root finding on the binomial tails (independent of stats.py)."""
    tail = (1 - confidence) / 2
    lower = 0.0 if k == 0 else brentq(lambda p: binom.sf(k - 1, n, p) - tail, 1e-12, 1 - 1e-12)
    upper = 1.0 if k == n else brentq(lambda p: binom.cdf(k, n, p) - tail, 1e-12, 1 - 1e-12)
    return lower, upper


def test_clopper_pearson_against_closed_forms_and_its_definition():
    assert clopper_pearson(0, 10)[1] == pytest.approx(1 - 0.05 ** (1 / 10))
    assert clopper_pearson(10, 10)[0] == pytest.approx(0.05 ** (1 / 10))
    for k, n in [(1, 7), (13, 20), (97, 100), (50, 100)]:
        assert clopper_pearson(k, n) == pytest.approx(_exact_interval(k, n), abs=1e-9)


@POOLS_IN_TURN
@pytest.mark.slow
def test_figures_plot_the_success_tradeoff_and_timing_tables_of_the_records(tmp_path):
    out = tmp_path / "run"
    campaign = Campaign(objects=("power_drill", "box"), uncertainties=("low", "high"),
                        strategies=("open-loop", "rrg-goal", "rrg-info:1", "rrg-info:2", "rrg-info-entropy:1"),
                        trials=6, target_successes=(0.5, 0.9), seed=5)
    run_campaign(campaign, out, executor=LocalPool(2), trial_fn=functools.partial(stand_in_trial, success_rate=0.6))
    made = make_figures(out)
    names = sorted(p.name for p in made["files"])
    assert names == ["bumps.png", "reliability.png", "selection_time.png", "success_high.png", "success_low.png",
                     "tradeoff_box_high.png", "tradeoff_box_low.png", "tradeoff_power_drill_high.png",
                     "tradeoff_power_drill_low.png", "trials.csv.gz"]
    from matplotlib.image import imread
    for path in (p for p in made["files"] if p.suffix == ".png"):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        height, width = imread(path).shape[:2]
        assert width >= 500 and height >= 350
    raw = [json.loads(line) for line in _lines(results_path(out))]
    # Fig. 4/5 table: every (level, object, strategy) at the target 0.9, counts and intervals recomputed here.
    table = made["tables"]["success"]
    assert len(table) == 2 * 2 * 5
    for row in table:
        cell = [r for r in raw if (r["uncertainty"], r["object"], r["strategy"], r["target_success"])
                == (row["uncertainty"], row["object"], row["strategy"], 0.9)]
        k = sum(r["success"] for r in cell)
        assert (row["trials"], row["successes"]) == (6, k)
        assert (row["lower"], row["upper"]) == pytest.approx(_exact_interval(k, 6), abs=1e-9)
    # Fig. 6 table for the drill at high uncertainty: mean actions and success per (strategy, target).
    tradeoff = made["tables"]["tradeoff"]["power_drill/high"]
    assert {(r["strategy"], r["target_success"]) for r in tradeoff} == {
        (s, t) for s in ("rrg-goal", "rrg-info:1", "rrg-info:2", "rrg-info-entropy:1") for t in (0.5, 0.9)}
    for row in tradeoff:
        cell = [r for r in raw if (r["object"], r["uncertainty"], r["strategy"], r["target_success"])
                == ("power_drill", "high", row["strategy"], row["target_success"])]
        assert row["mean_actions"] == pytest.approx(np.mean([r["actions"] for r in cell]))
        assert row["successes"] == sum(r["success"] for r in cell)
    # Selection time against depth: the medians of the first steps' times.
    timing = {(r["policy"], r["depth"]): r for r in made["tables"]["selection_time"]}
    assert set(timing) == {("rrg-info", 1), ("rrg-info", 2), ("rrg-info-entropy", 1)}
    for (policy, depth), row in timing.items():
        first = [r["steps"][0]["selection_time_s"] for r in raw if r["policy"] == policy and r["depth"] == depth]
        assert row["episodes"] == len(first) == 2 * 2 * 2 * 6
        assert row["first_median_s"] == pytest.approx(np.median(first))
    assert json.loads((out / "figures" / "summary.json").read_text())["success"] == json.loads(json.dumps(table))
    # Reliability: every executed final grasp of a risk-computing strategy lands in one bin of 1 - risk.
    reliability = made["tables"]["reliability"]
    finals = [r for r in raw if r["strategy"] != "open-loop"]
    assert sum(row["grasps"] for row in reliability) == len(finals)
    assert sum(row["successes"] for row in reliability) == sum(r["success"] for r in finals)
    for row in reliability:
        predicted = [1 - r["steps"][-1]["risk"] for r in finals]
        inside = [q for q in predicted if row["bin_lo"] <= q < row["bin_hi"] or (row["bin_hi"] == 1.0 and q == 1.0)]
        assert row["grasps"] == len(inside) and row["mean_predicted"] == pytest.approx(np.mean(inside))


def test_the_trial_table_holds_each_record_once_in_campaign_order(tmp_path):
    campaign = Campaign(objects=("power_drill", "box"), uncertainties=("low", "high"),
                        strategies=("rrg-info:2", "open-loop", "rrg-info:1"), trials=3, target_successes=(0.9, 0.5))
    records = [stand_in_trial(t.to_dict(), success_rate=0.5) for t in campaign.expand()]
    records[4] = records[4] | {"status": "error", "success": False, "steps": [], "actions": 0,
                               "failure_reason": "error: RuntimeError: the plant diverged"}
    written = write_trial_table(list(reversed(records)), tmp_path / "trials.csv.gz")
    rows = read_trial_table(written)
    assert list(rows[0]) == list(COLUMNS) and len(rows) == len(records)
    by_id = {r["trial_id"]: r for r in records}
    assert sorted(by_id) == sorted(row["trial_id"] for row in rows)
    for row in rows:
        record = by_id[row["trial_id"]]
        # Floats to six significant digits; the steps name each WRT with its risk.
        assert float(row["true_x_m"]) == pytest.approx(record["true_pose"]["x_m"], rel=1e-5, abs=1e-9)
        assert float(row["true_theta_deg"]) == pytest.approx(record["true_pose"]["theta_deg"], rel=1e-5, abs=1e-9)
        assert int(row["seed"]) == record["seed"] and int(row["pose_seed"]) == record["pose_seed"]
        assert float(row["wall_time_s"]) == pytest.approx(record["wall_time_s"], rel=1e-5)
        assert row["success"] == ("1" if record["success"] else "0")
        if not record["steps"]:
            continue   # the errored trial, below
        wrts, risks = zip(*(part.split("@") for part in row["steps"].split(";")))
        assert list(wrts) == [s["wrt"] for s in record["steps"]]
        assert [float(r) for r in risks] == pytest.approx([s["risk"] for s in record["steps"]], rel=1e-5)
    errored = next(row for row in rows if row["trial_id"] == records[4]["trial_id"])
    assert (errored["status"], errored["steps"], errored["final_risk"]) == ("error", "", "")
    assert "plant diverged" in errored["failure_reason"]
    # Rows run object, level, strategy (open-loop, rrg-info:1, rrg-info:2), target, robot, index.
    order = [(r["object"], r["uncertainty"], r["strategy"], float(r["target_success"]), int(r["index"])) for r in rows]
    rank = {"open-loop": 0, "rrg-info:1": 1, "rrg-info:2": 2}
    assert order == sorted(order, key=lambda k: (k[0], k[1], rank[k[2]], k[3], k[4]))
    # Same records, same bytes (no time stamp in the gzip header), whatever order they come in.
    again = write_trial_table(records, tmp_path / "again.csv.gz")
    assert again.read_bytes() == written.read_bytes() and written.read_bytes()[4:8] == bytes(4)   # MTIME 0


def test_the_bump_table_counts_probes_that_moved_the_object_and_the_spread_of_the_rest():
    from wrt_drake.experiments.stats import bump_table

    def step(before, after, kind="info", final=False):
        return _step_record(0, kind=kind, final=final, true_pose_before=before, true_pose_after=after)

    still = [0.1, 0.2, 0.3]
    box = {"object": "box", "steps": [
        step(still, [0.1 + 0.001, 0.2, 0.3]),                      # 1 mm in x: stays
        step(still, [0.1, 0.2 - 0.002, 0.3]),                      # 2 mm in y: stays
        step(still, [0.1, 0.2, 0.3 + 0.04]),                       # 0.04 rad = 4 mm of d_p: stays
        step(still, [0.1 + 0.006, 0.2 + 0.008, 0.3]),              # 10 mm: bumped
        step(still, [0.5, 0.5, 1.0], kind="reorient"),             # re-orientations move it on purpose
        step(still, [0.3, 0.2, 0.3], kind="goal", final=True)]}    # the final grasp lifts it
    wrapped = {"object": "cup", "steps": [step([0, 0, np.pi - 0.01], [0, 0, -np.pi + 0.01], kind="goal")]}
    rows = {r["object"]: r for r in bump_table([box, wrapped, {"object": "can", "steps": []}])}
    assert set(rows) == {"box", "cup", "all"}
    b = rows["box"]
    assert (b["probes"], b["moved"], b["moved_fraction"]) == (4, 1, 0.25)
    assert b["moved_mean_d_p_m"] == pytest.approx(0.010)
    assert b["stay_rms_x_m"] == pytest.approx(np.sqrt(0.001 ** 2 / 3))
    assert b["stay_rms_y_m"] == pytest.approx(np.sqrt(0.002 ** 2 / 3))
    assert b["stay_rms_theta_rad"] == pytest.approx(np.sqrt(0.04 ** 2 / 3))
    assert (b["lower"], b["upper"]) == pytest.approx(_exact_interval(1, 4), abs=1e-9)
    # theta wraps: -pi + 0.01 after pi - 0.01 is a 0.02 rad turn, not 2 pi
    assert rows["cup"]["moved"] == 0 and rows["cup"]["stay_rms_theta_rad"] == pytest.approx(0.02)
    assert (rows["all"]["probes"], rows["all"]["moved"]) == (5, 1)


# ---- real episodes through the command line ---------------------------------------------------------------

def _default_sigint():
    # A test run started in the background (``nohup make test &``) inherits SIGINT ignored, and Python then
    # keeps ignoring it; a user's Ctrl-C reaches a foreground campaign, so give the child the default.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cli(*args, **popen):
    return subprocess.Popen([sys.executable, "-m", "wrt_drake.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint, **popen)


def _wait_for_lines(path: Path, count: int, process, timeout_s: float = 120.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and len(_lines(path)) >= count:
            return
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    raise AssertionError(f"{path}: fewer than {count} records after {timeout_s} s")


@POOLS_IN_TURN
@pytest.mark.slow
def test_killed_and_interrupted_campaigns_resume_without_losing_or_repeating_a_trial(tmp_path):
    out = tmp_path / "run"
    # 24 short trials (about 1 s each): long enough that an interrupt lands before the end on any machine.
    options = ["experiment", "--out", str(out), "--objects", "can", "--uncertainty", "none",
               "--strategies", "open-loop", "rrg-goal", "--trials", "12", "--workers", "2", "--no-progress"]
    path = results_path(out)
    expected = sorted(t.trial_id for t in Campaign(objects=("can",), uncertainties=("none",),
                                                    strategies=("open-loop", "rrg-goal"), trials=12).expand())
    # 1. Ctrl-C after the first record: exit 130, told how to resume.
    first = _cli(*options)
    _wait_for_lines(path, 1, first)
    first.send_signal(signal.SIGINT)
    _, err = first.communicate(timeout=60)
    assert first.returncode == 130, err
    assert f"resume with: wrt-drake experiment --out {out} --resume" in err
    recorded = _lines(path)
    assert 1 <= len(recorded) < 24
    # 2. Resume, then SIGKILL the whole process group (main and workers) after one more record, as a crash
    #    would, and leave a torn line as if the kill had landed inside a write.
    second = _cli(*options, "--resume", start_new_session=True)
    _wait_for_lines(path, len(recorded) + 1, second)
    os.killpg(second.pid, signal.SIGKILL)
    second.communicate(timeout=30)
    recorded = _lines(path)
    assert len(recorded) < 24, "the campaign finished before it could be killed"
    with open(path, "ab") as handle:
        handle.write(b'{"trial_id": "can/none/rrg-goal/t0.9/floating/3", "succ')
    # 3. Resume (no campaign options: they come from the manifest) to the end.
    third = _cli("experiment", "--out", str(out), "--resume", "--no-progress")
    stdout, err = third.communicate(timeout=300)
    assert third.returncode == 0, err
    assert "torn trailing line" in err and "24/24 trials recorded" in stdout
    final = _lines(path)
    assert final[:len(recorded)] == recorded                       # nothing recorded was lost or rewritten
    assert sorted(_ids_in_file(path)) == expected                  # every trial exactly once
    records = read_results(path).records
    assert all(r["status"] == "grasped" and r["failure_reason"] is None for r in records if r["success"])
    assert all(r["steps"] and "selection_time_s" in r["steps"][0] for r in records)


@POOLS_IN_TURN
@pytest.mark.slow
def test_the_quick_campaign_runs_end_to_end_with_its_figures(tmp_path):
    out = tmp_path / "quick"
    run = _cli("experiment", "--quick", "--out", str(out), "--figures", "--workers", "2", "--no-progress")
    stdout, err = run.communicate(timeout=600)
    assert run.returncode == 0, err
    assert "12/12 trials recorded" in stdout
    records = read_results(results_path(out)).records
    assert len(records) == 12 and {r["strategy"] for r in records} == {"open-loop", "rrg-goal", "rrg-info:1"}
    for record in records:
        assert record["actions"] >= 1 and record["wall_time_s"] > 0 and isinstance(record["success"], bool)
        assert all(isinstance(step["risk"], float) and step["selection_time_s"] >= 0 for step in record["steps"])
        assert (record["failure_reason"] is None) == record["success"]
    # Strategies were compared on identical true poses.
    for name in ("can", "box"):
        for index in (0, 1):
            poses = {json.dumps(r["true_pose"]) for r in records if r["object"] == name and r["index"] == index}
            assert len(poses) == 1
    assert sum(r["success"] for r in records) >= 9            # easy cells: the can and the box at low uncertainty
    for name in ("success_low.png", "tradeoff_can_low.png", "selection_time.png", "summary.json"):
        assert (out / "figures" / name).stat().st_size > 1000
    assert "wrote" in stdout and "Clopper-Pearson" in stdout
    summary = (out / "figures" / "summary.md").read_text()
    assert "| can |" in summary and "**low, rrg-goal, at least 90 %**" in summary   # the claim it has data for
    assert "rrg-info:2" not in summary and "paper: low rrg-goal >= 90%" in stdout
    assert {r["code"]["commit"] for r in records} == {records[0]["code"]["commit"]}      # one run, one commit
    assert f"Records: 12 by {records[0]['code']['commit'] or 'an unrecorded commit'}." in summary
    # `wrt-drake figures DIR` draws the same from the folder.
    again = subprocess.run([sys.executable, "-m", "wrt_drake.cli", "figures", str(out), "--into", str(tmp_path / "f")],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "f" / "success_low.png").stat().st_size > 1000
    # The trial table holds every real record once, with its steps' WRTs and risks and the commit.
    rows = {row["trial_id"]: row for row in read_trial_table(out / "figures" / "trials.csv.gz")}
    assert set(rows) == {r["trial_id"] for r in records}
    for record in records:
        row = rows[record["trial_id"]]
        assert [part.split("@")[0] for part in row["steps"].split(";")] == [s["wrt"] for s in record["steps"]]
        assert float(row["final_risk"]) == pytest.approx(record["steps"][-1]["risk"], rel=1e-5)
        assert (row["success"] == "1") == record["success"] and row["commit"] == (record["code"]["commit"] or "")
    assert (tmp_path / "f" / "trials.csv.gz").read_bytes() == (out / "figures" / "trials.csv.gz").read_bytes()


def test_local_workers_are_replaced_after_a_bounded_number_of_trials(tmp_path):
    # A Drake episode leaves memory behind in its process: each worker must be recycled before it grows.
    from wrt_drake.experiments.executors import TRIALS_PER_WORKER

    campaign = Campaign(objects=("can",), uncertainties=("low",), strategies=("open-loop",),
                        trials=TRIALS_PER_WORKER + 5, seed=0)
    records = list(LocalPool(1).run([t.to_dict() for t in campaign.expand()], stand_in_trial))
    assert len(records) == TRIALS_PER_WORKER + 5
    served = collections.Counter(record["pid"] for record in records)
    assert len(served) >= 2 and max(served.values()) <= TRIALS_PER_WORKER

"""Calibration as a figure and a test (issue 16, item 6): the reliability table and its 5-point rule, the cap
report, the permutation test, and drawing them from a committed folder's trial table. No simulation: the
records are made here."""

import json

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import binom

from wrt_drake.experiments.calibration import (calibration_verdict, cap_table, cap_verdicts, final_grasp,
                                               reliability_table)
from wrt_drake.experiments.figures import make_figures
from wrt_drake.experiments.mean_test import stratified_permutation_test
from wrt_drake.experiments.table_records import records_from_table
from wrt_drake.experiments.trial_table import write_trial_table


def _exact_interval(k, n, confidence=0.90):
    """Clopper-Pearson from its definition (binomial tails), independent of stats.py."""
    tail = (1 - confidence) / 2
    lower = 0.0 if k == 0 else brentq(lambda p: binom.sf(k - 1, n, p) - tail, 1e-12, 1 - 1e-12)
    upper = 1.0 if k == n else brentq(lambda p: binom.cdf(k, n, p) - tail, 1e-12, 1 - 1e-12)
    return lower, upper


def _grasp(risk, success, strategy="rrg-info:2", status="grasped", robot="floating", actions=3, target=0.9,
           name="box", index=0):
    """A trial table style record (final_risk, no steps)."""
    return {"trial_id": f"{name}/{strategy}/{robot}/{target}/{index}", "object": name, "uncertainty": "high",
            "strategy": strategy, "target_success": target, "robot": robot, "index": index, "success": success,
            "status": status, "actions": actions, "final_risk": risk, "steps": None}


def _bin_of(predicted_success, n, successes, **fields):
    return [_grasp(1.0 - predicted_success, i < successes, index=i, **fields) for i in range(n)]


def test_a_calibrated_record_set_passes_the_5_point_rule_in_every_judged_bin():
    # Predicted 0.35, 0.65, 0.95 with 200 grasps each, measured exactly that; and a bin of 10 grasps 40 points
    # off: too few to judge, so it does not decide.
    records = (_bin_of(0.35, 200, 70) + _bin_of(0.65, 200, 130) + _bin_of(0.95, 200, 190) + _bin_of(0.15, 10, 6))
    rows = {round(r["bin_lo"], 1): r for r in reliability_table(records)}
    assert sorted(rows) == [0.1, 0.3, 0.6, 0.9]
    for lo, (q, k) in {0.3: (0.35, 70), 0.6: (0.65, 130), 0.9: (0.95, 190)}.items():
        row = rows[lo]
        assert (row["grasps"], row["successes"]) == (200, k)
        assert row["mean_predicted"] == pytest.approx(q) and row["measured"] == pytest.approx(k / 200)
        assert (row["lower"], row["upper"]) == pytest.approx(_exact_interval(k, 200), abs=1e-9)
        assert row["judged"] and row["passes"] and row["difference"] == pytest.approx(0.0, abs=1e-12)
    assert not rows[0.1]["judged"] and rows[0.1]["passes"] is None and rows[0.1]["difference"] == pytest.approx(0.45)
    verdict = calibration_verdict(list(rows.values()))["floating"]
    assert verdict["met"] is True and (verdict["judged"], verdict["passed"], verdict["grasps"]) == (3, 3, 610)


def test_a_pessimistic_risk_fails_the_rule_where_it_is_off_by_more_than_5_points():
    # The pattern: right near 0.95, far too pessimistic at 0.45 (measured 0.86), 4 points off at 0.75.
    records = _bin_of(0.95, 400, 380) + _bin_of(0.45, 100, 86) + _bin_of(0.75, 100, 79)
    rows = {round(r["bin_lo"], 1): r for r in reliability_table(records)}
    assert rows[0.9]["passes"] and rows[0.7]["passes"] and not rows[0.4]["passes"]
    assert rows[0.4]["difference"] == pytest.approx(0.41) and rows[0.7]["difference"] == pytest.approx(0.04)
    verdict = calibration_verdict(list(rows.values()))["floating"]
    assert verdict["met"] is False and verdict["passed"] == 2 and verdict["max_difference"] == pytest.approx(0.41)


def test_only_executed_final_grasps_count_per_robot_from_steps_or_the_table():
    full = {"strategy": "rrg-goal", "status": "grasped", "success": True, "robot": "wam",
            "steps": [{"risk": 0.8, "final": False}, {"risk": 0.2, "final": True}]}
    assert final_grasp(full) == pytest.approx(0.8)
    assert final_grasp(full | {"steps": [{"risk": 0.2, "final": False}]}) is None      # did not end on a grasp
    assert final_grasp(_grasp(0.3, True, strategy="open-loop")) is None
    assert final_grasp(_grasp(0.3, False, status="object_lost")) is None
    assert final_grasp(_grasp(None, True)) is None
    rows = reliability_table([full, _grasp(0.3, True), _grasp(0.3, False, status="object_lost")])
    assert [(r["robot"], r["grasps"], round(r["bin_lo"], 1)) for r in rows] == [("wam", 1, 0.8), ("floating", 1, 0.7)]


def test_the_cap_report_counts_episodes_at_the_cap_with_the_risk_still_at_least_delta():
    records = ([_grasp(0.3, True, actions=10, name="pitcher", index=i) for i in range(3)]       # at the cap
               + [_grasp(0.05, True, actions=10, name="pitcher", index=3)]                      # cap, risk < delta
               + [_grasp(0.3, True, actions=4, name="box", index=i) for i in range(9)]          # stopped earlier
               + [_grasp(0.3, False, actions=10, name="box", index=9)]
               + [_grasp(0.6, True, actions=10, strategy="rrg-goal", name="box")]
               + [_grasp(0.99, False, actions=1, strategy="open-loop", name="box")])            # no risk decision
    rows = {(r["strategy"], r["object"]): r for r in cap_table(records)}
    assert set(rows) == {("rrg-goal", "box"), ("rrg-info:2", "pitcher"), ("rrg-info:2", "box"), ("rrg-info:2", "all")}
    assert (rows[("rrg-info:2", "pitcher")]["at_cap"], rows[("rrg-info:2", "pitcher")]["episodes"]) == (3, 4)
    assert rows[("rrg-info:2", "box")]["fraction"] == pytest.approx(0.1)
    assert (rows[("rrg-info:2", "all")]["at_cap"], rows[("rrg-info:2", "all")]["episodes"]) == (4, 14)
    (goal,) = cap_verdicts(list(rows.values()))
    assert goal["strategy"] == "rrg-info:2" and goal["fraction"] == pytest.approx(4 / 14)
    assert not goal["overall_met"] and goal["worst_object"] == "pitcher" and not goal["per_object_met"]
    few = cap_verdicts(cap_table([_grasp(0.3, True, actions=10, index=0)]
                                 + [_grasp(0.3, True, actions=2, index=i) for i in range(1, 20)]))
    assert few[0]["overall_met"] and few[0]["per_object_met"]          # 1 of 20: 5 %


def test_the_permutation_test_separates_different_means_and_not_equal_distributions():
    rng = np.random.default_rng(11)
    fewer = {0.5: rng.poisson(3.0, 40), 0.9: rng.poisson(5.0, 40)}
    more = {0.5: rng.poisson(4.5, 40), 0.9: rng.poisson(6.5, 40)}
    different = stratified_permutation_test(fewer, more, permutations=5000, seed=1)
    assert different["difference"] == pytest.approx(np.mean([fewer[t].mean() - more[t].mean() for t in (0.5, 0.9)]))
    assert different["difference"] < 0 and different["p_value"] < 0.001
    assert different["p_value"] >= 1 / 5001                    # never 0: the observed labelling counts
    assert stratified_permutation_test(fewer, more, permutations=5000, seed=1) == different      # seeded
    # Its level and power over 40 data sets drawn here: p < 0.05 in at most 5 of 40 when both draw from the same
    # distribution (2 expected), in at least 38 of 40 when the means differ by 1.5 actions.
    level = power = 0
    for _ in range(40):
        a = {0.5: rng.poisson(3.0, 40), 0.9: rng.poisson(5.0, 40)}
        b = {0.5: rng.poisson(3.0, 40), 0.9: rng.poisson(5.0, 40)}
        c = {0.5: rng.poisson(4.5, 40), 0.9: rng.poisson(6.5, 40)}
        level += stratified_permutation_test(a, b, permutations=1000, seed=1)["p_value"] < 0.05
        power += stratified_permutation_test(a, c, permutations=1000, seed=1)["p_value"] < 0.05
    assert level <= 5 and power >= 38
    # Within-target exchange: a strategy run only at a hard target is not "slower" for it.
    a, b = {0.5: [3, 3, 4, 4], 0.9: [7, 7, 8, 8] * 5}, {0.5: [3, 4, 3, 4] * 5, 0.9: [8, 7, 8, 7]}
    stratified = stratified_permutation_test(a, b, permutations=2000, seed=2)
    assert stratified["difference"] == pytest.approx(0.0) and stratified["p_value"] > 0.9
    with pytest.raises(ValueError, match="no target with trials of both"):
        stratified_permutation_test({0.5: [1]}, {0.9: [1]})


def _stand_in_records():
    records = []
    for index in range(60):
        risk = [0.05, 0.35, 0.65][index % 3]
        records.append({"trial_id": f"power_drill/high/rrg-info:{1 + index % 2}/t0.9/floating/{index}",
                        "object": "power_drill", "uncertainty": "high", "strategy": f"rrg-info:{1 + index % 2}",
                        "policy": "rrg-info", "depth": 1 + index % 2, "target_success": 0.9, "robot": "floating",
                        "index": index, "seed": index, "pose_seed": index,
                        "true_pose": {"x_m": 0.0, "y_m": 0.0, "theta_deg": 0.0}, "success": index % 4 != 0,
                        "status": "grasped", "failure_reason": None, "actions": 2 + index % 5,
                        "steps": [{"step": 0, "wrt": "goal", "kind": "goal", "final": True, "risk": risk,
                                   "map_pose": [0.0, 0.0, 0.0], "reason": "test"}],
                        "wall_time_s": 1.0, "code": {"version": "0.1", "commit": "abc"}})
    return records


def test_a_committed_folder_is_drawn_from_its_trial_table_keeping_what_the_table_lacks(tmp_path):
    records = _stand_in_records()
    folder = tmp_path / "fig"
    folder.mkdir()
    write_trial_table(records, folder / "trials.csv.gz")
    back = {r["trial_id"]: r for r in records_from_table(folder / "trials.csv.gz")}
    for r in records:
        row = back[r["trial_id"]]
        assert (row["success"], row["actions"], row["status"], row["strategy"], row["depth"]) == \
            (r["success"], r["actions"], r["status"], r["strategy"], r["depth"])
        assert row["final_risk"] == pytest.approx(r["steps"][-1]["risk"])
    kept = {"selection_time": [{"policy": "rrg-info", "depth": 2, "first_median_s": 0.05}], "bumps": [{"x": 1}],
            "code": [{"version": "0.1", "commit": "abc", "records": 60}]}
    (folder / "summary.json").write_text(json.dumps(kept))
    table_bytes = (folder / "trials.csv.gz").read_bytes()
    made = make_figures(folder, folder)
    assert made["from_table"]
    names = sorted(p.name for p in made["files"])
    assert names == ["reliability.png", "success_high.png", "tradeoff_power_drill_high.png"]
    assert (folder / "trials.csv.gz").read_bytes() == table_bytes          # the source is not rewritten
    summary = json.loads((folder / "summary.json").read_text())
    assert {k: summary[k] for k in kept} == kept
    # the same reliability as from the full records
    assert summary["reliability"] == json.loads(json.dumps(reliability_table(records)))
    text = (folder / "summary.md").read_text()
    assert "## Calibration of the final grasps" in text and "| rrg-info:2 | rrg-info:1 |" in text
    assert "at the 10-action cap" in text


def test_a_folder_without_records_is_refused_naming_both_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="results.jsonl.*trials.csv.gz"):
        make_figures(tmp_path)

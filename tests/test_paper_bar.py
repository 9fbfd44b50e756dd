"""The paper's claims judged on success and trade-off tables (no simulation: tables built from counts)."""

import numpy as np
import pytest

from wrt_drake.experiments.paper_bar import (SUCCESS_CLAIMS, SuccessClaim, check_success_claims,
                                             check_tradeoff_claims, summary_markdown, verdict)
from wrt_drake.experiments.stats import clopper_pearson


def _row(level, name, strategy, successes, trials=100, actions=5.0, target=0.9):
    lower, upper = clopper_pearson(successes, trials)
    return {"uncertainty": level, "object": name, "strategy": strategy, "target_success": target,
            "trials": trials, "successes": successes, "success_rate": successes / trials, "lower": lower,
            "upper": upper, "mean_actions": actions, "errors": 0}


@pytest.mark.parametrize("successes, bar, above, expected", [
    (98, 0.97, True, "met"), (97, 0.97, True, "met"),
    (94, 0.97, True, "short"),          # 94 % but the 90 % interval reaches 97 %
    (88, 0.97, True, "missed"),         # the interval's top is below 97 %
    (15, 0.20, False, "met"), (25, 0.20, False, "short"), (35, 0.20, False, "missed")])
def test_a_verdict_places_the_bar_against_the_rate_and_its_interval(successes, bar, above, expected):
    row = _row("low", "can", "rrg-info:2", successes)
    assert verdict(row, bar, above) == expected
    if expected != "met":       # short: the bar lies inside the 90 % interval; missed: outside it
        assert (row["lower"] <= bar <= row["upper"]) == (expected == "short")


def test_claims_judge_every_object_but_the_exempt_ones():
    claim = next(c for c in SUCCESS_CLAIMS if c.level == "low" and c.strategy == "rrg-info:2")
    rows = [_row("low", "can", "rrg-info:2", 100), _row("low", "cup", "rrg-info:2", 95),
            _row("low", "box", "rrg-info:2", 80), _row("low", "tea_box", "rrg-info:2", 40),
            _row("low", "can", "rrg-goal", 10), _row("high", "can", "rrg-info:2", 10)]
    (check,) = check_success_claims(rows, claims=(claim,))
    by_object = {e["object"]: e for e in check["objects"]}
    assert set(by_object) == {"can", "cup", "box"} and [e["object"] for e in check["exempt"]] == ["tea_box"]
    assert by_object["can"]["verdict"] == "met" and by_object["can"]["gap"] == 0.0
    assert by_object["cup"]["verdict"] == "short" and by_object["cup"]["gap"] == pytest.approx(0.02)
    assert by_object["box"]["verdict"] == "missed" and by_object["box"]["gap"] == pytest.approx(0.17)
    assert check["counts"] == {"met": 1, "short": 1, "missed": 1}
    # A claim the table has no rows for is left out, not reported as met.
    assert check_success_claims(rows, claims=(SuccessClaim("x", "low", "rrg-info:3", 0.9),)) == []


def _tradeoff(strategy, cells):
    return [_row("high", "power_drill", strategy, k, trials=40, actions=a, target=t) for t, k, a in cells]


def _trials(strategy, target, actions, name="power_drill", level="high"):
    return [{"object": name, "uncertainty": level, "strategy": strategy, "target_success": target, "actions": a,
             "status": "grasped", "success": True} for a in actions]


def test_fig6_claims_are_judged_by_the_permutation_test_on_mean_actions():
    rng = np.random.default_rng(3)
    few, many = (lambda: rng.integers(2, 5, 40)), (lambda: rng.integers(5, 9, 40))      # about 3 and 6.5 actions
    records = (_trials("rrg-info:1", 0.5, many()) + _trials("rrg-info:1", 0.9, many())
               + _trials("rrg-info:2", 0.5, few()) + _trials("rrg-info:2", 0.9, few())
               + _trials("rrg-info:3", 0.5, few()) + _trials("rrg-info:3", 0.9, few())
               + _trials("rrg-info-entropy:1", 0.5, few()) + _trials("rrg-info-entropy:1", 0.9, few())
               + _trials("rrg-info:2", 0.5, few(), name="box"))           # another object: not looked at
    checks = {(c["a"], c["b"]): c for c in check_tradeoff_claims(records)}
    deeper = checks[("rrg-info:2", "rrg-info:1")]
    assert deeper["verdict"] == "met" and deeper["difference"] < -2.5 and deeper["p_value"] < 0.001
    assert (deeper["n_a"], deeper["n_b"], deeper["targets"]) == (80, 80, [0.5, 0.9])
    assert checks[("rrg-info:3", "rrg-info:2")]["verdict"] == "met"          # no fewer: same distribution
    assert checks[("rrg-info:3", "rrg-info:2")]["p_value"] > 0.05
    assert checks[("rrg-info:1", "rrg-info-entropy:1")]["verdict"] == "missed"  # entropy leaves needed fewer
    # a claim whose strategies share no target is left out
    assert check_tradeoff_claims(_trials("rrg-info:1", 0.5, [3]) + _trials("rrg-info:2", 0.9, [3])) == []


def test_the_markdown_summary_lists_tables_claims_and_the_drills_tradeoff():
    success = [_row("low", "can", "rrg-info:2", 100), _row("low", "cup", "rrg-info:2", 80)]
    tradeoff = _tradeoff("rrg-info:1", [(0.5, 24, 3.0), (0.9, 37, 7.0)]) + \
        _tradeoff("rrg-info:2", [(0.5, 30, 2.5), (0.9, 38, 4.0)])
    tests = check_tradeoff_claims(_trials("rrg-info:1", 0.5, [6, 7, 8] * 10) + _trials("rrg-info:2", 0.5, [2, 3] * 10))
    text = summary_markdown({"interval": "90% two-sided Clopper-Pearson", "success": success, "fig6_tests": tests,
                             "tradeoff": {"power_drill/high": tradeoff, "can/low": tradeoff[:1]},
                             "code": [{"version": "0.1.0", "commit": "abc", "records": 150},
                                      {"version": None, "commit": None, "records": 50}]})
    assert "Records: 150 by abc; 50 by an unrecorded commit." in text
    lower, upper = clopper_pearson(80, 100)
    assert f"| cup | 80 % [{100 * lower:.0f}, {100 * upper:.0f}], 5.0, n=100 |" in text
    assert "| **all** | 180/200 (90.0 %) |" in text
    assert f"- cup: missed, 80.0 % [{100 * lower:.0f}, {100 * upper:.0f}] of 100, 17.0 points from the bar" in text
    assert "searching deeper" in text
    assert (f"| rrg-info:2 | rrg-info:1 | 50 % | 20 / 30 | {2.5 - 7.0:+.2f} | {tests[0]['p_value']:.4f} | **met** |"
            in text)
    assert "can/low" not in text        # one target: no trade-off to show

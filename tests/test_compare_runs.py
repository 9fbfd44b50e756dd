"""Re-run comparison: timings and provenance ignored, every episode field compared exactly."""

import json

import numpy as np

from wrt_drake.experiments.compare import compare_runs


def record(trial_id, **changes):
    base = {"trial_id": trial_id, "success": True, "wall_time_s": 3.2, "host": "a", "pid": 11,
            "code": {"commit": "abc"}, "grasp_error": {"dx": 0.0123, "dtheta": -0.01},
            "steps": [{"step": 0, "wrt": "goal", "risk": 0.25, "selection_time_s": 0.02,
                       "true_pose_after": [0.01, 0.02, 0.1]}]}
    base.update(changes)
    return base


def write(path, records):
    path.mkdir()
    (path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def test_runs_that_differ_only_in_timing_and_provenance_are_identical(tmp_path):
    a = write(tmp_path / "a", [record("t/0"), record("t/1")])
    other_run = record("t/0", wall_time_s=9.9, host="b", pid=12, code={"commit": "def"})
    other_run["steps"][0]["selection_time_s"] = 0.5
    b = write(tmp_path / "b", [other_run, record("t/1")])
    comparison = compare_runs(a, b)
    assert comparison.identical and comparison.shared == ["t/0", "t/1"]


def test_a_last_bit_change_in_a_recorded_pose_is_a_different_episode(tmp_path):
    moved = record("t/0")
    moved["steps"][0]["true_pose_after"][2] = float(np.nextafter(0.1, 1.0))
    comparison = compare_runs(write(tmp_path / "a", [record("t/0")]), write(tmp_path / "b", [moved]))
    assert not comparison.identical
    assert comparison.differing["t/0"].startswith(".steps[0].true_pose_after[2]")


def test_missing_keys_steps_and_unshared_trials_are_reported(tmp_path):
    fewer_steps = record("t/0", steps=[])
    no_error = record("t/1")
    del no_error["grasp_error"]
    a = write(tmp_path / "a", [record("t/0"), record("t/1"), record("t/2")])
    b = write(tmp_path / "b", [fewer_steps, no_error])
    comparison = compare_runs(a, b)
    assert comparison.differing["t/0"] == ".steps: 1 items against 0"
    assert "grasp_error" in comparison.differing["t/1"]
    assert comparison.only_in_a == ["t/2"] and "1 only in the first run" in comparison.summary()


def test_an_empty_comparison_is_not_called_identical(tmp_path):
    comparison = compare_runs(write(tmp_path / "a", [record("t/0")]), write(tmp_path / "b", [record("t/1")]))
    assert comparison.shared == [] and not comparison.identical

"""The lookahead search's model of an update, and the planner's prediction error (issue 16, item 3)."""

import json

import numpy as np
import pytest

from wrt_drake.experiments.prediction import prediction_error, prediction_error_of, prediction_pairs
from wrt_drake.systems.episode_step import EpisodeStep


def _step(step, risk, predicted=None, **more):
    record = {"step": step, "wrt": "probe", "kind": "info", "final": False, "risk": risk,
              "map_pose": [0.0, 0.0, 0.0], "reason": "test"}
    if predicted is not None:
        record["predicted_risk"] = predicted
    return record | more


def _record(name, steps):
    return {"trial_id": f"{name}-{len(steps)}-{steps[0]['risk']}", "object": name, "steps": steps}


def test_the_prediction_error_pairs_each_prediction_with_the_next_steps_risk():
    """realised - predicted per step: the next step's risk (the belief after the action) against the step's
    prediction; a final step, an action that was not executed, the step before an in-place lift and a record
    without predictions give no pair. Bias and MAE by hand: box errors +0.1 and -0.3, cup +0.2."""
    box = _record("box", [_step(0, 0.9, 0.5), _step(1, 0.6, 0.5), _step(2, 0.2, 0.1, final=True)])
    box2 = _record("box", [_step(0, 0.8, 0.4, outcome="unreachable"), _step(1, 0.8, 0.3),
                           _step(2, 0.0, 0.5), _step(3, 0.1, None, final=True)])
    cup = _record("cup", [_step(0, 0.7, 0.3), _step(1, 0.5, 0.2, final=False), _step(2, 0.4, None, final=True,
                                                                                    in_place=True)])
    old = _record("cup", [_step(0, 0.9), _step(1, 0.4, final=True)])       # a record from before the field
    assert [(p["predicted"], p["realised"]) for p in prediction_pairs(box)] == [(0.5, 0.6), (0.5, 0.2)]
    assert [(p["predicted"], p["realised"]) for p in prediction_pairs(box2)] == [(0.3, 0.0), (0.5, 0.1)]
    assert prediction_pairs(old) == []
    error = prediction_error([box, box2, cup, old])
    errors = [0.1, -0.3, -0.3, -0.4, 0.2]   # box: 0.6-0.5, 0.2-0.5; box2: 0.0-0.3, 0.1-0.5; cup: 0.5-0.3
    assert error["overall"]["pairs"] == 5
    assert error["overall"]["bias"] == pytest.approx(np.mean(errors))
    assert error["overall"]["mae"] == pytest.approx(np.mean(np.abs(errors)))
    assert error["objects"]["cup"] == pytest.approx({"pairs": 1, "bias": 0.2, "mae": 0.2})
    assert error["objects"]["box"]["bias"] == pytest.approx(np.mean(errors[:4]))


def test_campaign_folders_are_read_and_an_empty_one_is_named(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    record = _record("box", [_step(0, 0.9, 0.5), _step(1, 0.6, None, final=True)])
    (run / "results.jsonl").write_text(json.dumps(record) + "\n")
    assert prediction_error_of([run])["overall"] == pytest.approx({"pairs": 1, "bias": 0.1, "mae": 0.1})
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match="empty"):
        prediction_error_of([run, empty])


def test_a_step_record_keeps_its_prediction_and_an_old_record_still_loads():
    step = EpisodeStep(step=0, wrt="probe", kind="info", final=False, risk=0.9, map_pose=[0.0, 0.0, 0.0],
                       reason="test", predicted_risk=0.4, search_value=0.2)
    record = step.to_record()
    assert record["predicted_risk"] == 0.4 and record["search_value"] == 0.2
    assert EpisodeStep.from_record(record) == step
    old = {k: v for k, v in record.items() if k not in ("predicted_risk", "search_value")}
    assert EpisodeStep.from_record(old).predicted_risk is None

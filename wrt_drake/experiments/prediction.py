"""The planner's prediction error: the risk the lookahead search predicted after each action against the risk
the estimator then reported.

A step chosen by a search records ``predicted_risk``, ``sum_o Pr(o | b, tau) rho_0(SE(b, o, tau))`` for the
chosen WRT ``tau`` (:attr:`~wrt_drake.planning.search.SearchResult.predicted_risk`). The *realised* value is the
risk ``rho(tau*(w_hat(b')), b')`` the estimator's belief ``b'`` after that action has: the ``risk`` of the
episode's next step (the next decision, or the final grasp), which is computed from the updated belief. Over all
such pairs

``bias = mean(realised - predicted)``,  ``MAE = mean |realised - predicted|``;

a positive bias is an optimistic planner (the estimator reports more risk than the search expected).

Pairs are skipped when there is no next step (the episode ended on the action), when the action was not
executed (``outcome`` set: unreachable, or it ended the episode), and when the next step lifts the grasp
already held (its ``risk`` is that grasp's, not the MAP grasp's). Records without ``predicted_risk`` (older
campaigns, or the procedures that do not search) give no pairs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wrt_drake.experiments.results import read_results, results_path


def prediction_pairs(record: dict) -> list[dict]:
    """``[{step, wrt, predicted, realised}, ...]`` of one trial record (see the module docstring)."""
    steps = sorted(record.get("steps") or [], key=lambda s: s["step"])
    pairs = []
    for step, after in zip(steps, steps[1:]):
        predicted = step.get("predicted_risk")
        if predicted is None or step.get("final") or step.get("outcome") is not None or after.get("in_place"):
            continue
        pairs.append({"step": step["step"], "wrt": step["wrt"], "predicted": float(predicted),
                      "realised": float(after["risk"])})
    return pairs


def _summary(errors: list[float]) -> dict:
    e = np.asarray(errors, dtype=float)
    return {"pairs": int(len(e)), "bias": float(e.mean()) if len(e) else float("nan"),
            "mae": float(np.abs(e).mean()) if len(e) else float("nan")}


def prediction_error(records) -> dict:
    """``{"overall": {pairs, bias, mae}, "objects": {name: {pairs, bias, mae}}}`` over every step with a
    prediction in ``records`` (errors ``realised - predicted``; see the module docstring)."""
    overall, per_object = [], {}
    for record in records:
        for pair in prediction_pairs(record):
            error = pair["realised"] - pair["predicted"]
            overall.append(error)
            per_object.setdefault(record["object"], []).append(error)
    return {"overall": _summary(overall),
            "objects": {name: _summary(errors) for name, errors in sorted(per_object.items())}}


def prediction_error_of(folders) -> dict:
    """:func:`prediction_error` over the records of the campaign folders ``folders`` (each holding
    ``results.jsonl``); a folder without records raises FileNotFoundError naming it."""
    records = []
    for folder in folders:
        read = read_results(results_path(Path(folder)))
        if not read.records:
            raise FileNotFoundError(f"{results_path(Path(folder))}: no trial records")
        records += read.records
    return prediction_error(records)


def prediction_lines(error: dict) -> list[str]:
    """The prediction error in words, one line overall and one per object (empty without pairs)."""
    overall = error["overall"]
    if not overall["pairs"]:
        return []
    lines = [f"planner's prediction error (realised - predicted risk after an action): bias "
             f"{overall['bias']:+.3f}, mean absolute error {overall['mae']:.3f} over {overall['pairs']} step(s)"]
    for name, row in error["objects"].items():
        lines.append(f"    {name:<14} bias {row['bias']:+.3f}, mean absolute error {row['mae']:.3f} "
                     f"over {row['pairs']} step(s)")
    return lines

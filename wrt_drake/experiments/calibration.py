"""Is the risk a probability? The reliability of the predicted success at the final grasp, and the cap report.

Every final grasp of a procedure that computes the risk (all but open-loop) was chosen with a predicted
success ``q = 1 - rho(tau*(w_hat(b)), b)``. Binned by ``q`` (``[lo, hi)``, the last bin closed), a bin of ``n``
grasps of which ``k`` succeeded has the *measured* success ``k / n`` with its two-sided 90 % Clopper-Pearson
interval, and the *mean predicted* success ``q_bar``. Issue 16's goal: in every bin with at least
:data:`MIN_GRASPS` final grasps, ``|k / n - q_bar| <= TOLERANCE`` (5 points). A calibrated belief puts every
bin on the diagonal; a pessimistic one above it (more succeed than predicted).

Only episodes that ended with their final grasp executed (``status`` ``grasped``) count: an episode whose
object was lost (or that was unreachable, or raised) never stopped on a risk. The cap report counts, per
object and strategy, the episodes that ended at the action cap (``actions == MAX_ACTIONS``: the goal forced
after the ninth action) with the risk still at least ``delta = 1 - target success``: issue 16's goal is under
:data:`CAP_GOAL_OVERALL` (10 %) of the RRG-Info episodes, and no object over :data:`CAP_GOAL_PER_OBJECT` (25 %).

Records may be full trial records (with ``steps``) or rows of a trial table (with ``final_risk``):
:func:`final_grasp` reads both.
"""

from __future__ import annotations

import math

import numpy as np

from wrt_drake.experiments.stats import _ordered, clopper_pearson, strategy_sort_key
from wrt_drake.planning.procedures import MAX_ACTIONS

#: Bins of the predicted success ``1 - risk``: ten of 0.1.
SUCCESS_BINS = tuple(np.round(np.linspace(0.0, 1.0, 11), 10))
#: The calibration goal: bins of at least this many grasps within this much (absolute) of the diagonal.
MIN_GRASPS = 50
TOLERANCE = 0.05
#: The cap goals: fractions of the RRG-Info episodes ending at the cap with the risk >= delta.
CAP_GOAL_OVERALL = 0.10
CAP_GOAL_PER_OBJECT = 0.25


def final_risk(record: dict) -> float | None:
    """The risk of the record's last decision: from its steps (a full record) or its ``final_risk`` (a trial
    table row); None when it has neither."""
    steps = record.get("steps")
    if steps:
        risk = steps[-1].get("risk")
    else:
        risk = record.get("final_risk")
    if risk is None or risk == "":
        return None
    risk = float(risk)
    return risk if math.isfinite(risk) else None


def final_grasp(record: dict) -> float | None:
    """The predicted success ``1 - risk`` of the record's executed final grasp, or None when it has none: an
    open-loop trial (no decision on the risk), an episode not ended by its final grasp (status other than
    ``grasped``), or a full record whose last step is not a final grasp."""
    if record.get("strategy", "").startswith("open-loop") or record.get("status") != "grasped":
        return None
    steps = record.get("steps")
    if steps and not steps[-1].get("final", False):
        return None
    risk = final_risk(record)
    return None if risk is None else 1.0 - risk


def _bin_row(predicted: np.ndarray, succeeded: np.ndarray, lo: float, hi: float) -> dict:
    n, k = len(predicted), int(succeeded.sum())
    lower, upper = clopper_pearson(k, n)
    mean = float(predicted.mean())
    measured = k / n
    judged = n >= MIN_GRASPS
    return {"bin_lo": lo, "bin_hi": hi, "grasps": n, "successes": k, "mean_predicted": mean,
            "measured": measured, "lower": lower, "upper": upper, "difference": abs(measured - mean),
            "judged": judged, "passes": (abs(measured - mean) <= TOLERANCE) if judged else None}


def reliability_table(records, bins=SUCCESS_BINS) -> list[dict]:
    """Per robot and bin of predicted success (module docstring): ``robot``, ``bin_lo``, ``bin_hi``,
    ``grasps``, ``successes``, ``mean_predicted``, ``measured`` with its 90 % interval ``lower``/``upper``,
    ``difference`` = ``|measured - mean_predicted|``, ``judged`` (``grasps >= MIN_GRASPS``) and ``passes``
    (within ``TOLERANCE``; None when not judged). Empty bins are left out."""
    edges = np.asarray(bins, dtype=float)
    rows = []
    finals = [(r, q) for r in records if (q := final_grasp(r)) is not None]
    for robot in _ordered(r.get("robot", "floating") for r, _ in finals):
        mine = [(r, q) for r, q in finals if r.get("robot", "floating") == robot]
        predicted = np.array([q for _, q in mine])
        succeeded = np.array([bool(r["success"]) for r, _ in mine])
        which = np.clip(np.searchsorted(edges, predicted, side="right") - 1, 0, len(edges) - 2)
        for b in range(len(edges) - 1):
            chosen = which == b
            if chosen.any():
                rows.append({"robot": robot} | _bin_row(predicted[chosen], succeeded[chosen], float(edges[b]),
                                                        float(edges[b + 1])))
    return rows


def calibration_verdict(rows: list[dict]) -> dict:
    """Per robot: the bins judged, those that pass, the largest difference among the judged, and ``met``
    (every judged bin passes; None when no bin has ``MIN_GRASPS`` grasps)."""
    out = {}
    for robot in _ordered(r["robot"] for r in rows):
        judged = [r for r in rows if r["robot"] == robot and r["judged"]]
        out[robot] = {"judged": len(judged), "passed": sum(bool(r["passes"]) for r in judged),
                      "max_difference": max((r["difference"] for r in judged), default=None),
                      "met": all(r["passes"] for r in judged) if judged else None,
                      "grasps": sum(r["grasps"] for r in rows if r["robot"] == robot)}
    return out


def ended_at_cap(record: dict, max_actions: int = MAX_ACTIONS) -> bool:
    """Whether the episode took the last action the cap allows with the risk still >= delta = 1 - target."""
    risk = final_risk(record)
    delta = 1.0 - float(record["target_success"])
    return int(record.get("actions", 0)) >= max_actions and risk is not None and risk >= delta


def cap_table(records, max_actions: int = MAX_ACTIONS) -> list[dict]:
    """Per (robot, uncertainty, target, strategy, object) of the risk-computing strategies: ``episodes``,
    ``at_cap`` (:func:`ended_at_cap`) and ``fraction``; and per (robot, uncertainty, target, strategy) a row with
    ``object`` "all"."""
    chosen = [r for r in records if not r["strategy"].startswith("open-loop") and r.get("status") != "error"]
    rows = []
    keys = _ordered((r.get("robot", "floating"), r["uncertainty"], float(r["target_success"])) for r in chosen)
    for robot, level, target in keys:
        group = [r for r in chosen if (r.get("robot", "floating"), r["uncertainty"], float(r["target_success"]))
                 == (robot, level, target)]
        for strategy in sorted(_ordered(r["strategy"] for r in group), key=strategy_sort_key):
            of_strategy = [r for r in group if r["strategy"] == strategy]
            names = _ordered(r["object"] for r in of_strategy)
            for name in names + (["all"] if len(names) > 1 else []):
                cell = of_strategy if name == "all" else [r for r in of_strategy if r["object"] == name]
                capped = sum(ended_at_cap(r, max_actions) for r in cell)
                rows.append({"robot": robot, "uncertainty": level, "target_success": target, "strategy": strategy,
                             "object": name, "episodes": len(cell), "at_cap": capped, "fraction": capped / len(cell)})
    return rows


def cap_verdicts(rows: list[dict]) -> list[dict]:
    """Issue 16's cap goals, per (robot, level, target) of every RRG-Info strategy: the fraction of its
    episodes over all objects ending at the cap below ``CAP_GOAL_OVERALL``, and no object's above
    ``CAP_GOAL_PER_OBJECT``."""
    keys = ("robot", "uncertainty", "target_success", "strategy")
    out = []
    for group in _ordered(tuple(r[k] for k in keys) for r in rows if r["strategy"].startswith("rrg-info:")):
        objects = [r for r in rows if tuple(r[k] for k in keys) == group and r["object"] != "all"]
        episodes = sum(r["episodes"] for r in objects)
        fraction = sum(r["at_cap"] for r in objects) / episodes
        worst = max(objects, key=lambda r: r["fraction"])
        out.append(dict(zip(keys, group)) | {"episodes": episodes, "fraction": fraction,
                                             "worst_object": worst["object"], "worst_fraction": worst["fraction"],
                                             "overall_met": fraction < CAP_GOAL_OVERALL,
                                             "per_object_met": worst["fraction"] <= CAP_GOAL_PER_OBJECT})
    return out

"""The tables behind the figures, computed from the records of a results file.

Success rates carry a two-sided 90 % **Clopper-Pearson** (exact binomial) confidence interval:
``lower = Beta^-1(0.05; k, n - k + 1)``, ``upper = Beta^-1(0.95; k + 1, n - k)`` for ``k`` successes in ``n``
trials (``lower = 0`` when ``k = 0``, ``upper = 1`` when ``k = n``). It is conservative (covers at least
90 %), and stays sensible at rates of 0 % and 100 %, where much of the paper's data lies.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import beta

from wrt_drake import poses
from wrt_drake.belief.transition import POSE_METRIC_M_PER_RAD
from wrt_drake.planning.procedures import POLICIES
from wrt_drake.systems.episode_step import EpisodeStep

INTERVAL_METHOD = "Clopper-Pearson (exact binomial)"
CONFIDENCE = 0.90
_POLICY_ORDER = {policy: rank for rank, policy in enumerate(POLICIES)}


def clopper_pearson(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Two-sided exact binomial interval (lower, upper) for a success rate (see the module docstring)."""
    k, n = int(successes), int(trials)
    if n <= 0:
        return 0.0, 1.0
    tail = (1.0 - confidence) / 2.0
    lower = 0.0 if k == 0 else float(beta.ppf(tail, k, n - k + 1))
    upper = 1.0 if k == n else float(beta.ppf(1.0 - tail, k + 1, n - k))
    return lower, upper


def strategy_sort_key(name: str):
    """open-loop, rrg-goal, rrg-info:1, rrg-info:2, ..., rrg-info-entropy:1, ..."""
    policy, _, depth = name.partition(":")
    return _POLICY_ORDER.get(policy, 9), int(depth or 0), name


def _ordered(values) -> list:
    """Distinct values in order of first appearance."""
    return list(dict.fromkeys(values))


def fig45_target(records) -> float | None:
    """The target success a Fig. 4/5 chart shows: 0.9 when recorded (the paper's), else the highest recorded."""
    targets = {float(r["target_success"]) for r in records}
    if not targets:
        return None
    return 0.9 if 0.9 in targets else max(targets)


def _cell(records) -> dict:
    n = len(records)
    k = sum(bool(r["success"]) for r in records)
    lower, upper = clopper_pearson(k, n)
    return {"trials": n, "successes": k, "success_rate": k / n if n else float("nan"), "lower": lower,
            "upper": upper, "mean_actions": float(np.mean([r["actions"] for r in records])) if n else float("nan"),
            "errors": sum(r.get("status") == "error" for r in records)}


def success_table(records, target_success: float | None = None) -> list[dict]:
    """Fig. 4/5: one row per (uncertainty, object, strategy) at ``target_success`` (default
    :func:`fig45_target`): trials, successes, success_rate, lower/upper (90 % Clopper-Pearson), mean_actions."""
    target = fig45_target(records) if target_success is None else float(target_success)
    chosen = [r for r in records if float(r["target_success"]) == target]
    rows = []
    for level in _ordered(r["uncertainty"] for r in chosen):
        at_level = [r for r in chosen if r["uncertainty"] == level]
        for name in _ordered(r["object"] for r in at_level):
            of_object = [r for r in at_level if r["object"] == name]
            for strategy in sorted(_ordered(r["strategy"] for r in of_object), key=strategy_sort_key):
                cell = [r for r in of_object if r["strategy"] == strategy]
                rows.append({"uncertainty": level, "object": name, "strategy": strategy,
                             "target_success": target} | _cell(cell))
    return rows


def tradeoff_cells(records) -> list[tuple[str, str]]:
    """The (object, uncertainty) pairs a Fig. 6 trade-off is drawn for: those recorded at two or more target
    successes; if there is none, one pair (the drill at high uncertainty when recorded, else the first)."""
    pairs = _ordered((r["object"], r["uncertainty"]) for r in records)
    several = [p for p in pairs if len({float(r["target_success"]) for r in records
                                        if (r["object"], r["uncertainty"]) == p}) >= 2]
    if several or not pairs:
        return several
    for preferred in (("power_drill", "high"), ("power_drill", "low")):
        if preferred in pairs:
            return [preferred]
    return pairs[:1]


def tradeoff_table(records, object_name: str, uncertainty: str) -> list[dict]:
    """Fig. 6: for one object and level, one row per (strategy, target_success): mean_actions (the average
    number of actions executed) against success_rate with its interval. Open-loop is left out (always one
    action, no target)."""
    chosen = [r for r in records if r["object"] == object_name and r["uncertainty"] == uncertainty
              and r["strategy"] != "open-loop"]
    rows = []
    for strategy in sorted(_ordered(r["strategy"] for r in chosen), key=strategy_sort_key):
        of_strategy = [r for r in chosen if r["strategy"] == strategy]
        for target in sorted({float(r["target_success"]) for r in of_strategy}):
            cell = [r for r in of_strategy if float(r["target_success"]) == target]
            rows.append({"object": object_name, "uncertainty": uncertainty, "strategy": strategy,
                         "target_success": target} | _cell(cell))
    return rows


def record_steps(record: dict) -> list[EpisodeStep]:
    """The steps of a trial record (none for a record without steps, e.g. a trial that raised)."""
    return [EpisodeStep.from_record(step) for step in record.get("steps") or []]


def selection_time_table(records) -> list[dict]:
    """Action-selection time against search depth: per (policy, depth) of the search procedures, the wall
    time (s) the procedure took to choose the *first* action of each episode (as the paper reports), median,
    quartiles and count, and the median over all decisions. Trials whose steps carry no
    ``selection_time_s`` are left out."""
    rows = []
    searched = [r for r in records if r.get("depth") and r.get("steps")]
    keys = sorted({(r["policy"], int(r["depth"])) for r in searched}, key=lambda k: (_POLICY_ORDER.get(k[0], 9), k[1]))
    for policy, depth in keys:
        cell = [record_steps(r) for r in searched if r["policy"] == policy and int(r["depth"]) == depth]
        first = [steps[0].selection_time_s for steps in cell if steps[0].selection_time_s is not None]
        every = [s.selection_time_s for steps in cell for s in steps if s.selection_time_s is not None]
        if not first:
            continue
        q25, median, q75 = (float(v) for v in np.percentile(first, [25, 50, 75]))
        rows.append({"policy": policy, "depth": depth, "episodes": len(first), "first_median_s": median,
                     "first_q25_s": q25, "first_q75_s": q75, "all_median_s": float(np.median(every)),
                     "decisions": len(every)})
    return rows


#: A probe moved the object ("bumped" it) when ``d_p`` between its true poses before and after exceeds this (m).
BUMP_THRESHOLD_M = 0.005


def _motion(step: EpisodeStep) -> np.ndarray:
    """(dx m, dy m, dtheta rad, d_p m) of the object over one step, from its recorded true poses."""
    before = np.asarray(step.true_pose_before, dtype=float)
    after = np.asarray(step.true_pose_after, dtype=float)
    d = after - before
    d[2] = poses.wrap_angle(d[2])
    return np.append(d, np.sqrt(d[0] ** 2 + d[1] ** 2 + (POSE_METRIC_M_PER_RAD * d[2]) ** 2))


def bump_table(records, threshold_m: float = BUMP_THRESHOLD_M) -> list[dict]:
    """The transition model's evidence (section IV-B): how the object really moved in the probes (the
    non-final goal and information WRTs; re-orientations move it on purpose and final grasps lift it), from
    each step's true poses before and after (simulation only). Per object, and over all (``object`` "all",
    when there are two or more objects):
    the probes, those that moved the object by more than ``threshold_m`` of ``d_p`` (the paper's pose metric,
    1 cm ~ 0.1 rad) with the fraction's 90 % Clopper-Pearson interval (compare ``p_bump``), the mean ``d_p``
    of those, and the root-mean-square motion of the rest in x, y (m), theta (rad) and ``d_p`` (compare
    ``sigma_stay``, which blurs each axis by that much)."""
    motions: dict[str, list] = {}
    for r in records:
        for step in record_steps(r):
            if step.final or step.kind == "reorient" or step.true_pose_before is None:
                continue
            motion = _motion(step)
            if np.all(np.isfinite(motion)):
                motions.setdefault(r["object"], []).append(motion)
    rows = []
    groups = [(name, np.array(m)) for name, m in sorted(motions.items())]
    if len(groups) > 1:
        groups.append(("all", np.vstack([m for _, m in groups])))
    for name, m in groups:
        moved = m[:, 3] > threshold_m
        k, n = int(moved.sum()), len(m)
        lower, upper = clopper_pearson(k, n)
        stay = m[~moved]
        rms = np.sqrt((stay ** 2).mean(axis=0)) if len(stay) else np.full(4, np.nan)
        rows.append({"object": name, "probes": n, "moved": k, "moved_fraction": k / n, "lower": lower,
                     "upper": upper, "threshold_m": threshold_m,
                     "moved_mean_d_p_m": float(m[moved, 3].mean()) if k else float("nan"),
                     "stay_rms_x_m": float(rms[0]), "stay_rms_y_m": float(rms[1]),
                     "stay_rms_theta_rad": float(rms[2]), "stay_rms_d_p_m": float(rms[3])})
    return rows

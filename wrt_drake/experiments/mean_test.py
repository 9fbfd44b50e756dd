"""Do two strategies need different numbers of actions? A stratified two-sample permutation test.

Fig. 6's claims (deeper search needs fewer actions; risk leaves beat entropy leaves) are about the mean
number of actions at equal target success. For strategies A and B with trials at the targets
``t = 1..T`` (``n_At`` and ``n_Bt`` trials, actions ``a`` and ``b``), the statistic is the mean over the targets
of the difference of means,

    D = (1 / T) sum_t (mean(a_t) - mean(b_t)),

so every target weighs alike (pooling over targets without letting a target's level of actions mix into
the comparison). Under the null hypothesis that A and B draw their actions from the same distribution at
each target, the labels A and B are exchangeable *within* a target: a permutation re-deals each target's
``n_At + n_Bt`` trials into groups of the same sizes. With ``R`` random permutations (seeded) giving ``D_r``,

    p = (1 + #{r : |D_r| >= |D|}) / (1 + R),

two-sided (the +1 counts the observed labelling, so ``p`` is never 0 and the test keeps its level with a
finite ``R``; Phipson and Smyth 2010). Targets where either strategy has no trial are left
out. A claim "A needs fewer actions than B" is *met* when ``D < 0`` and ``p < ALPHA``, *missed* when ``D > 0``
and ``p < ALPHA`` (B needs significantly fewer), and *not shown* otherwise.
"""

from __future__ import annotations

import numpy as np

ALPHA = 0.05
PERMUTATIONS = 20_000
SEED = 20100


def stratified_permutation_test(a_by_target: dict, b_by_target: dict, permutations: int = PERMUTATIONS,
                                seed: int = SEED) -> dict:
    """``{"difference": D, "p_value": p, "targets": [...], "n_a": ..., "n_b": ..., "per_target": [...]}`` for
    the samples ``a_by_target[t]`` and ``b_by_target[t]`` (sequences of numbers; module docstring). Each
    ``per_target`` entry has the target, both sizes and means, and their difference."""
    targets = sorted(t for t in a_by_target if len(a_by_target[t]) and len(b_by_target.get(t, ())))
    if not targets:
        raise ValueError("no target with trials of both strategies")
    if permutations < 1:
        raise ValueError(f"permutations must be >= 1, got {permutations}")
    rng = np.random.default_rng(seed)
    observed = 0.0
    null = np.zeros(permutations)
    per_target = []
    for t in targets:
        a = np.asarray(a_by_target[t], dtype=float)
        b = np.asarray(b_by_target[t], dtype=float)
        pooled = np.concatenate([a, b])
        diff = a.mean() - b.mean()
        observed += diff
        # permuted group means: the first len(a) of each random ordering are "A"
        order = np.argsort(rng.random((permutations, len(pooled))), axis=1)
        shuffled = pooled[order]
        null += shuffled[:, :len(a)].mean(axis=1) - shuffled[:, len(a):].mean(axis=1)
        per_target.append({"target_success": t, "n_a": len(a), "n_b": len(b), "mean_a": float(a.mean()),
                           "mean_b": float(b.mean()), "difference": float(diff)})
    observed /= len(targets)
    null /= len(targets)
    exceed = int(np.sum(np.abs(null) >= abs(observed) - 1e-12))
    return {"difference": float(observed), "p_value": (1 + exceed) / (1 + permutations), "targets": targets,
            "n_a": sum(e["n_a"] for e in per_target), "n_b": sum(e["n_b"] for e in per_target),
            "permutations": permutations, "seed": seed, "per_target": per_target}


def fewer_verdict(difference: float, p_value: float, alpha: float = ALPHA) -> str:
    """For the claim "A needs fewer actions than B" (module docstring): met, missed or not shown."""
    if p_value >= alpha:
        return "not shown"
    return "met" if difference < 0 else "missed"


def actions_by_target(records, strategy: str) -> dict:
    """``{target_success: [actions of each trial]}`` of one strategy (errored trials left out)."""
    out: dict[float, list] = {}
    for r in records:
        if r["strategy"] == strategy and r.get("status") != "error":
            out.setdefault(float(r["target_success"]), []).append(int(r["actions"]))
    return out

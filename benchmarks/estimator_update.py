"""The belief estimator's cost per action, the current code against an older revision, on the same updates.

Runs the episodes of :mod:`episode` (``episode.EPISODES``: a 10-action drill, a 1-action box, a 2-action cup)
once, recording every ``SE(b, a, o)`` the estimator did (:meth:`StateEstimator.update`: the belief, the
observation, the re-orientation, and the result). Then it replays those updates, ``--repeats`` rounds, in two
fresh processes taking turns: one importing this checkout's ``wrt_drake``, one importing ``--reference`` (a git
revision, extracted once under ``$WRT_DRAKE_CACHE/benchmark_reference/``, so its numba caches are kept). Each
process replays every update once untimed (imports, numba) and then ``--repeats`` times, and checks that every
posterior and every :class:`UpdateInfo` is bit for bit the recorded one. It prints the best seconds of each
update under both, the totals, the seconds per action and the ratio.

    WRT_DRAKE_CACHE=.cache/wrt_drake python benchmarks/estimator_update.py [--repeats 3] [--reference 1661f1c]

The default reference is the last commit before the estimator's speed-ups of issue 18.
"""

from __future__ import annotations

import argparse
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: The last commit before the estimator's speed-ups of issue 18.
DEFAULT_REFERENCE = "1661f1c"
REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import episode  # noqa: E402  (benchmarks/episode.py: the episodes and how they are run)


def record(path: Path) -> int:
    """Run ``episode.EPISODES`` (after ``episode.WARM_UP``), pickle every top-level update to ``path``; returns
    the actions executed."""
    from wrt_drake.belief import estimator

    updates, depth = [], [0]
    original = estimator.StateEstimator.update

    def recording(self, belief, observation, reorientation=None):
        depth[0] += 1
        try:
            out = original(self, belief, observation, reorientation)
        finally:
            depth[0] -= 1
        if depth[0] == 0:       # a re-orientation's update calls update() once more inside
            updates.append({"estimator": self, "belief": belief, "observation": observation,
                            "reorientation": reorientation, "posterior": out[0], "info": out[1]})
        return out

    estimator.StateEstimator.update = recording
    try:
        episode.run(episode.WARM_UP, "floating")
        updates.clear()
        actions = sum(int(episode.run(spec, "floating")["actions"]) for spec in episode.EPISODES)
    finally:
        estimator.StateEstimator.update = original
    with open(path, "wb") as f:
        pickle.dump({"updates": updates, "actions": actions}, f)
    return actions


def same_belief(a, b) -> bool:
    if a.grid != b.grid or not np.array_equal(a.p, b.p) or (a.remainder is None) != (b.remainder is None):
        return False
    return a.remainder is None or (a.remainder.grid == b.remainder.grid and np.array_equal(a.remainder.p, b.remainder.p))


def same_info(a, b) -> bool:
    fields = ("log_evidence", "max_log_likelihood", "tempered", "temper_power", "active_cells", "warnings", "refined")
    return all(getattr(a, f) == getattr(b, f) for f in fields)


def replay(path: Path, repeats: int) -> None:
    """(In the child process.) Print one line per update: its best seconds over ``repeats`` timed replays and
    whether the result is the recorded one."""
    with open(path, "rb") as f:
        updates = pickle.load(f)["updates"]
    for u in updates:       # imports, numba caches
        u["estimator"].update(u["belief"], u["observation"], u["reorientation"])
    for u in updates:
        best = np.inf
        for _ in range(repeats):
            start = time.perf_counter()
            posterior, info = u["estimator"].update(u["belief"], u["observation"], u["reorientation"])
            best = min(best, time.perf_counter() - start)
        same = same_belief(posterior, u["posterior"]) and same_info(info, u["info"])
        print(f"{best:.6f} {'same' if same else 'DIFFERENT'}", flush=True)


def reference_tree(revision: str) -> Path:
    """``revision``'s tree, extracted once under ``$WRT_DRAKE_CACHE/benchmark_reference/<commit>``."""
    from wrt_drake.cache import cache_dir

    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", f"{revision}^{{commit}}"],
                            check=True, capture_output=True, text=True).stdout.strip()
    tree = cache_dir() / "benchmark_reference" / commit
    if not (tree / "wrt_drake").is_dir():
        tree.parent.mkdir(parents=True, exist_ok=True)
        partial = Path(tempfile.mkdtemp(dir=tree.parent, prefix=f"{commit}.partial."))
        archive = subprocess.run(["git", "-C", str(REPO), "archive", commit], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(partial)], input=archive, check=True)
        os.replace(partial, tree)
    return tree


def child(source: Path, path: Path, repeats: int) -> list[tuple[float, bool]]:
    env = dict(os.environ, PYTHONPATH=str(source))
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--replay", str(path),
                          "--repeats", str(repeats)], env=env, check=True, capture_output=True, text=True).stdout
    rows = [line.split() for line in out.splitlines() if line.strip()]
    return [(float(seconds), flag == "same") for seconds, flag in rows]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3, help="timed replays of every update per round")
    parser.add_argument("--rounds", type=int, default=2, help="processes per code version, taking turns")
    parser.add_argument("--reference", default=DEFAULT_REFERENCE, help="the git revision to compare with")
    parser.add_argument("--replay", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.repeats < 1 or args.rounds < 1:
        parser.error("--repeats and --rounds must be at least 1")
    if args.replay is not None:
        replay(args.replay, args.repeats)
        return
    try:
        reference = reference_tree(args.reference)
    except subprocess.CalledProcessError as e:
        parser.error(f"--reference {args.reference!r} is not a revision of {REPO}: {e.stderr.strip() if e.stderr else e}")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "updates.pkl"
        actions = record(path)
        best = {"current": None, "reference": None}
        for _ in range(args.rounds):
            for label, source in (("reference", reference), ("current", REPO)):
                rows = child(source, path, args.repeats)
                if not all(same for _, same in rows):
                    bad = [k for k, (_, same) in enumerate(rows) if not same]
                    raise SystemExit(f"the {label} code's posteriors differ from the recorded ones at updates {bad}")
                seconds = np.array([s for s, _ in rows])
                best[label] = seconds if best[label] is None else np.minimum(best[label], seconds)
    n = len(best["current"])
    episodes = ", ".join(" ".join(map(str, spec[:3])) for spec in episode.EPISODES)
    print(f"{n} updates over {actions} actions (episodes: {episodes})")
    print(f"{'update':>6}{'reference s':>13}{'current s':>11}{'ratio':>8}")
    for k in range(n):
        r, c = best["reference"][k], best["current"][k]
        print(f"{k:>6}{r:>13.4f}{c:>11.4f}{r / c:>8.2f}")
    total_r, total_c = float(best["reference"].sum()), float(best["current"].sum())
    print(f"{'total':>6}{total_r:>13.3f}{total_c:>11.3f}{total_r / total_c:>8.2f}")
    print(f"per action: {total_r / actions:.3f} s reference ({args.reference}), {total_c / actions:.3f} s current: "
          f"{total_r / total_c:.2f}x less estimator time; every posterior bit for bit the recorded one in both")


if __name__ == "__main__":
    main()

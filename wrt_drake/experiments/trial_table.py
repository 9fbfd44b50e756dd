"""One row per trial: the campaign's records in a small, committable table (``trials.csv.gz``).

A results file holds every step's grid, poses and timings (about 3 kB per trial, 19 MB for the Fig. 4/5
campaign). The trial table keeps what the issue asks each record to say, which is what anyone re-judging
the report needs: the trial's identity and seeds, its true pose, the WRT chosen and the risk at each step,
the number of actions, success, failure reason, wall time, and the commit that made it: about 50 bytes per
trial gzipped (300 kB for the Fig. 4/5 campaign).

Floats are written to :data:`SIGNIFICANT_DIGITS` significant digits (a pose to a micrometre, a risk to
1e-6). The file is deterministic: rows sorted by (object, uncertainty, strategy, target success, robot,
index) and a gzip header without a time stamp, so the same records always give the same bytes and a
re-drawn table shows no spurious diff.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
from pathlib import Path

from wrt_drake.cache import atomic_write_bytes
from wrt_drake.experiments.stats import strategy_sort_key
from wrt_drake.systems.episode_step import EpisodeStep

#: The columns, in order. ``steps`` is ``wrt@risk`` per action, joined by ``;`` (risk empty when the
#: strategy computes none); ``final_risk`` is the risk of the last step.
COLUMNS = ("trial_id", "object", "uncertainty", "strategy", "target_success", "robot", "index", "seed",
           "pose_seed", "true_x_m", "true_y_m", "true_theta_deg", "success", "status", "failure_reason",
           "actions", "final_risk", "steps", "wall_time_s", "commit")
#: Significant digits of every float in the table.
SIGNIFICANT_DIGITS = 6


def _number(value) -> str:
    """A float to :data:`SIGNIFICANT_DIGITS` significant digits; empty for a missing or non-finite value."""
    if value is None:
        return ""
    value = float(value)
    return f"{value:.{SIGNIFICANT_DIGITS}g}" if math.isfinite(value) else ""


def _steps_text(steps) -> str:
    return ";".join(f"{step.wrt}@{_number(step.risk)}" for step in steps)


def trial_row(record: dict) -> dict:
    """The table's row for one trial record (a dict keyed by :data:`COLUMNS`, every value text)."""
    pose = record.get("true_pose") or {}
    steps = [EpisodeStep.from_record(step) for step in record.get("steps") or []]
    code = record.get("code") or {}
    return {
        "trial_id": record["trial_id"], "object": record["object"], "uncertainty": record["uncertainty"],
        "strategy": record["strategy"], "target_success": _number(record["target_success"]),
        "robot": record["robot"], "index": str(record["index"]), "seed": str(record["seed"]),
        "pose_seed": str(record["pose_seed"]), "true_x_m": _number(pose.get("x_m")),
        "true_y_m": _number(pose.get("y_m")), "true_theta_deg": _number(pose.get("theta_deg")),
        "success": "1" if record.get("success") else "0", "status": record.get("status") or "",
        "failure_reason": record.get("failure_reason") or "", "actions": str(record.get("actions", len(steps))),
        "final_risk": _number(steps[-1].risk) if steps else "", "steps": _steps_text(steps),
        "wall_time_s": _number(record.get("wall_time_s")), "commit": code.get("commit") or "",
    }


def _row_order(record: dict):
    return (record["object"], record["uncertainty"], strategy_sort_key(record["strategy"]),
            float(record["target_success"]), record["robot"], int(record["index"]), record["trial_id"])


def trial_table_bytes(records) -> bytes:
    """The gzipped CSV of :func:`trial_row` for every record, sorted (see the module docstring)."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for record in sorted(records, key=_row_order):
        writer.writerow(trial_row(record))
    packed = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=packed, compresslevel=9, mtime=0) as handle:
        handle.write(text.getvalue().encode())
    return packed.getvalue()


def write_trial_table(records, path) -> Path:
    """Write the trial table to ``path`` atomically (never half-written)."""
    path = Path(path)
    atomic_write_bytes(path, trial_table_bytes(records))
    return path


def read_trial_table(path) -> list[dict]:
    """The rows of a trial table, as text (``csv.DictReader``)."""
    with gzip.open(path, "rt", newline="") as handle:
        return list(csv.DictReader(handle))

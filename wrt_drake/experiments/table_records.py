"""Trial records from a trial table (``trials.csv.gz``), for folders that hold no results file.

A committed campaign folder (``docs/results/fig45``) keeps the one-row-per-trial table, not the 19 MB results
file. Its rows give every table that needs only a trial's identity, outcome, number of actions and final
risk: the success and trade-off tables, the reliability of the final grasps, the cap report and the Fig. 6
tests. They carry no steps, so the selection-time and bump tables cannot be made from them.

:func:`records_from_table` turns each row into a record with the results file's keys for those
(``trial_id``, ``object``, ``uncertainty``, ``strategy``, ``policy``, ``depth``, ``target_success``, ``robot``,
``index``, ``success``, ``status``, ``failure_reason``, ``actions``, ``code``), ``steps`` None, and the row's
``final_risk`` as a float (None where empty).
"""

from __future__ import annotations

from pathlib import Path

from wrt_drake.experiments.trial_table import COLUMNS, read_trial_table

TABLE_NAME = "trials.csv.gz"


class TableError(ValueError):
    """A trial table that cannot be read as one (missing columns, bad numbers)."""


def _number(text: str) -> float | None:
    return float(text) if text != "" else None


def record_from_row(row: dict) -> dict:
    """One trial table row (text values, :data:`~wrt_drake.experiments.trial_table.COLUMNS`) as a record."""
    policy, _, depth = row["strategy"].partition(":")
    return {"trial_id": row["trial_id"], "object": row["object"], "uncertainty": row["uncertainty"],
            "strategy": row["strategy"], "policy": policy, "depth": int(depth) if depth else None,
            "target_success": float(row["target_success"]), "robot": row["robot"], "index": int(row["index"]),
            "success": row["success"] == "1", "status": row["status"], "failure_reason": row["failure_reason"] or None,
            "actions": int(row["actions"]), "final_risk": _number(row["final_risk"]), "steps": None,
            "code": {"version": None, "commit": row["commit"] or None}}


def records_from_table(path) -> list[dict]:
    """The records of the trial table at ``path`` (module docstring); :class:`TableError` naming the file and
    the row when a row cannot be read."""
    path = Path(path)
    rows = read_trial_table(path)
    if rows and set(COLUMNS) - set(rows[0]):
        raise TableError(f"{path}: not a trial table (missing columns {sorted(set(COLUMNS) - set(rows[0]))})")
    records = []
    for number, row in enumerate(rows, start=2):
        try:
            records.append(record_from_row(row))
        except (KeyError, ValueError) as error:
            raise TableError(f"{path}, line {number}: {error}") from error
    return records

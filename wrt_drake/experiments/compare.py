"""Are two campaign runs the same episodes? Trial records compared field by field, timings and provenance aside.

A change that should alter no episode (a refactor, a speed-up of the bookkeeping) is shown to do so by running
the same trials before and after it and comparing the records: every field must be equal — the steps (WRT, risk,
MAP pose, reason, true poses before and after), the grasp error, the outcome — except those that measure the
run rather than the episode (wall and selection times, the host, the process, the commit, the finish time).
Floats are compared exactly: a reordered sum that moves the last bit is a different episode. A record made
before a field existed is compared with the value it ran with (:func:`with_defaults`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

#: Keys that describe the run, not the episode (at any depth of a record).
RUN_KEYS = frozenset({"wall_time_s", "episode_wall_time_s", "selection_time_s", "finished_at", "host", "pid", "code"})


def with_defaults(record: dict) -> dict:
    """A record with the fields it lacks because it was made before they existed, at the value it ran with: a
    record without ``motion_profile`` ran with the baseline's motions."""
    from wrt_drake.experiments.campaign import MOTION_BEFORE_THE_FIELD

    return {"motion_profile": MOTION_BEFORE_THE_FIELD} | record


def episode_fields(value):
    """``value`` without the :data:`RUN_KEYS` (recursively): what a re-run of the same trial must reproduce."""
    if isinstance(value, dict):
        return {k: episode_fields(v) for k, v in value.items() if k not in RUN_KEYS}
    if isinstance(value, list):
        return [episode_fields(v) for v in value]
    return value


def first_difference(a, b, path: str = "") -> str | None:
    """Where ``a`` and ``b`` first differ (a dotted path and both values), or None when they are equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                return f"{path}.{key}: present in only one record"
            found = first_difference(a[key], b[key], f"{path}.{key}")
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items against {len(b)}"
        for k, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{path}[{k}]")
            if found:
                return found
        return None
    return None if a == b and type(a) is type(b) else f"{path}: {a!r} against {b!r}"


def load_records(path: Path) -> dict[str, dict]:
    """The trial records of a campaign folder (or a ``results.jsonl``), by ``trial_id``."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.jsonl"
    records = {}
    with open(path) as f:
        for line in f:
            if line.strip():
                record = json.loads(line)
                records[record["trial_id"]] = record
    return records


@dataclass
class Comparison:
    """The trials two runs share, and which of them differ (with the first difference of each)."""

    shared: list[str]
    differing: dict[str, str] = field(default_factory=dict)
    only_in_a: list[str] = field(default_factory=list)
    only_in_b: list[str] = field(default_factory=list)

    @property
    def identical(self) -> bool:
        return bool(self.shared) and not self.differing

    def summary(self) -> str:
        lines = [f"{len(self.shared) - len(self.differing)} of {len(self.shared)} shared trials identical"]
        lines += [f"  differs: {trial}: {where}" for trial, where in sorted(self.differing.items())]
        if self.only_in_a or self.only_in_b:
            lines.append(f"  not compared: {len(self.only_in_a)} only in the first run, "
                         f"{len(self.only_in_b)} only in the second")
        return "\n".join(lines)


def compare_runs(a: Path, b: Path) -> Comparison:
    """Compare the trials of runs ``a`` and ``b`` that have the same ``trial_id``."""
    records_a, records_b = load_records(a), load_records(b)
    shared = sorted(set(records_a) & set(records_b))
    comparison = Comparison(shared=shared, only_in_a=sorted(set(records_a) - set(records_b)),
                            only_in_b=sorted(set(records_b) - set(records_a)))
    for trial in shared:
        where = first_difference(episode_fields(with_defaults(records_a[trial])),
                                 episode_fields(with_defaults(records_b[trial])))
        if where:
            comparison.differing[trial] = where
    return comparison

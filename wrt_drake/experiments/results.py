"""The campaign folder: an append-only JSON Lines results file and the campaign manifest.

``DIR/results.jsonl`` holds one JSON object per finished trial, one line each. :func:`append_record` writes
a line with a single ``write`` under an exclusive ``fcntl`` lock, then flushes it to disk (``fsync``) before
returning, so a recorded trial survives a crash and concurrent writers never interleave. A writer killed in
the middle of a write can leave at most one torn line at the end; :func:`read_results` reports it and skips
it, and the next append first ends it with a newline so that the new record stands on a line of its own.

``DIR/campaign.json`` (the manifest) stores the campaign spec the records belong to; resuming with a
different spec is refused (:func:`check_manifest`). ``DIR/.campaign.lock`` is held (``flock``) by the one
process running the campaign, so two runs cannot record into the same folder at once.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from wrt_drake.cache import atomic_write_text
from wrt_drake.experiments.campaign import Campaign, CampaignError

RESULTS_NAME = "results.jsonl"
MANIFEST_NAME = "campaign.json"
LOCK_NAME = ".campaign.lock"


class ResultsError(RuntimeError):
    """The campaign folder cannot be used as asked (mismatched manifest, busy, already holds results)."""


def results_path(out_dir) -> Path:
    return Path(out_dir) / RESULTS_NAME


def manifest_path(out_dir) -> Path:
    return Path(out_dir) / MANIFEST_NAME


def _finite(value):
    """JSON has no NaN or infinity: such floats are stored as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def encode_record(record: dict) -> bytes:
    """One record as one line of JSON (UTF-8, ending in a newline; newlines inside strings are escaped)."""
    return (json.dumps(_finite(record), sort_keys=True, separators=(",", ":"), allow_nan=False) + "\n").encode()


def append_record(path, record: dict) -> None:
    """Append ``record`` as one line, durably (see the module docstring)."""
    data = encode_record(record)
    path = Path(path)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            size = os.fstat(fd).st_size
            if size:
                reader = os.open(path, os.O_RDONLY)
                try:
                    last = os.pread(reader, 1, size - 1)
                finally:
                    os.close(reader)
                if last != b"\n":   # a torn line from a writer that died mid-write: end it first
                    data = b"\n" + data
            written = os.write(fd, data)
            while written < len(data):   # regular files write everything at once; never leave half a line
                written += os.write(fd, data[written:])
            os.fsync(fd)
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


@dataclass
class ResultsRead:
    """What :func:`read_results` found: the records (first occurrence of each ``trial_id``, in file order),
    the unreadable lines as ``(line number, reason)`` (a torn trailing line among them), and ``trial_id``s
    that occurred more than once (the later copies are ignored)."""

    records: list = field(default_factory=list)
    bad_lines: list = field(default_factory=list)
    duplicates: list = field(default_factory=list)

    @property
    def ids(self) -> set:
        return {record["trial_id"] for record in self.records}

    def problems(self) -> list[str]:
        """Human-readable lines describing the unreadable and duplicated lines (empty when all is well)."""
        lines = [f"line {number}: {reason}; ignored" for number, reason in self.bad_lines]
        lines += [f"trial {trial_id} recorded more than once; the first record is used" for trial_id in self.duplicates]
        return lines


def read_results(path) -> ResultsRead:
    """Read a results file (a missing file reads as empty)."""
    found = ResultsRead()
    path = Path(path)
    if not path.exists():
        return found
    seen = set()
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        torn = number == len(lines)   # the last piece has no newline after it
        try:
            record = json.loads(line.decode())
        except (UnicodeDecodeError, json.JSONDecodeError):
            found.bad_lines.append((number, "torn trailing line (a write was interrupted)" if torn
                                    else "not valid JSON"))
            continue
        if not isinstance(record, dict) or not isinstance(record.get("trial_id"), str):
            found.bad_lines.append((number, "not a trial record (no trial_id)"))
            continue
        if record["trial_id"] in seen:
            found.duplicates.append(record["trial_id"])
            continue
        seen.add(record["trial_id"])
        found.records.append(record)
    return found


def write_manifest(out_dir, campaign: Campaign) -> None:
    """Store the campaign spec next to the results (atomically), with when it was created."""
    document = {"campaign": campaign.to_dict(), "created": utc_now(), "results": RESULTS_NAME}
    atomic_write_text(manifest_path(out_dir), json.dumps(document, indent=2) + "\n")


def read_manifest(out_dir) -> Campaign | None:
    """The campaign recorded in ``out_dir``'s manifest, or None when there is none."""
    path = manifest_path(out_dir)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
        return Campaign.from_dict(data["campaign"])
    except (json.JSONDecodeError, KeyError, TypeError, CampaignError) as error:
        raise ResultsError(f"{path}: not a campaign manifest ({error})") from error


def manifest_differences(recorded: Campaign, wanted: Campaign) -> list[str]:
    """The fields in which two campaign specs differ, as ``field: recorded X, now Y`` lines."""
    def every_field(campaign):   # defaults included (to_dict leaves the default path out), tuples as lists
        return {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(campaign).items()}

    old, new = every_field(recorded), every_field(wanted)
    return [f"{key}: recorded {old.get(key)!r}, now {new.get(key)!r}"
            for key in sorted(set(old) | set(new)) if old.get(key) != new.get(key)]


def check_manifest(out_dir, campaign: Campaign) -> None:
    """Raise :class:`ResultsError` unless ``out_dir``'s manifest records exactly ``campaign``."""
    recorded = read_manifest(out_dir)
    if recorded is None:
        raise ResultsError(f"{manifest_path(out_dir)}: missing; cannot tell which campaign the results belong to")
    differences = manifest_differences(recorded, campaign)
    if differences:
        raise ResultsError(
            f"{out_dir}: --resume refused: the campaign differs from the one recorded in {MANIFEST_NAME}:\n  "
            + "\n  ".join(differences)
            + "\nResume with the recorded options (or no options but --out and --resume), or use another --out.")


@contextlib.contextmanager
def campaign_lock(out_dir):
    """Hold ``out_dir``'s campaign lock for the duration; :class:`ResultsError` if another process holds it."""
    path = Path(out_dir) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ResultsError(f"{out_dir}: another wrt-drake experiment is running on this folder") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        os.close(fd)   # closing releases the lock


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")

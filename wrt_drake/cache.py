"""On-disk cache for derived data (signed-distance grids, convex decompositions, nominal observations).

Every entry is keyed by a SHA-256 hash of its inputs, so a changed input can never return a stale result,
and deleting the cache folder changes nothing but speed. The folder is ``$WRT_DRAKE_CACHE`` if set, else
``~/.cache/wrt_drake``. Nothing in it is ever committed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def cache_dir() -> Path:
    """The cache root, created on first use."""
    root = Path(os.environ.get("WRT_DRAKE_CACHE", Path.home() / ".cache" / "wrt_drake"))
    root.mkdir(parents=True, exist_ok=True)
    return root


def cache_key(*parts: Any) -> str:
    """A stable hex key from any mix of bytes, str, and JSON-serialisable values."""
    digest = hashlib.sha256()
    for part in parts:
        if isinstance(part, bytes):
            digest.update(part)
        elif isinstance(part, str):
            digest.update(part.encode())
        else:
            digest.update(json.dumps(part, sort_keys=True, default=str).encode())
        digest.update(b"\x00")
    return digest.hexdigest()[:32]


def cache_path(kind: str, key: str, suffix: str) -> Path:
    """Where the entry ``key`` of kind ``kind`` lives (the file may not exist yet)."""
    folder = cache_dir() / kind
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{key}{suffix}"


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a reader never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the user's usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Text variant of :func:`atomic_write_bytes`."""
    atomic_write_bytes(path, text.encode())


@contextlib.contextmanager
def computing(path: Path):
    """Hold an exclusive lock on the entry ``path`` while it is computed, so that processes sharing the cache
    (campaign workers, test workers) compute a missing entry once: the first takes the lock and computes,
    the others wait for it and then find the entry written. Use as ``with computing(path): if not
    path.exists(): write it``; the lock (``path.lock`` beside it, an advisory ``flock``) changes no result.
    Where ``fcntl`` does not exist (Windows) it does nothing."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a+b") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)

"""The cache computes a missing entry once when several processes share it."""

import threading
import time

from wrt_drake.cache import atomic_write_bytes, computing


def test_a_second_computer_waits_for_the_first_and_then_finds_the_entry(tmp_path):
    path = tmp_path / "sdf" / "entry.npz"
    inside = threading.Event()
    seen_by_second = []

    def first():
        with computing(path):
            inside.set()
            time.sleep(0.3)                       # a long computation
            atomic_write_bytes(path, b"grid")

    def second():
        inside.wait()
        with computing(path):                     # flock: blocks until the first lets go
            seen_by_second.append(path.read_bytes() if path.exists() else None)

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=10)
    assert seen_by_second == [b"grid"]


def test_the_lock_is_released_when_the_computation_fails(tmp_path):
    path = tmp_path / "entry.npz"
    try:
        with computing(path):
            raise RuntimeError("the build failed")
    except RuntimeError:
        pass
    done = threading.Event()

    def again():
        with computing(path):
            done.set()

    thread = threading.Thread(target=again)
    thread.start()
    thread.join(timeout=5)
    assert done.is_set()

"""The on-disk (and in-process) cache of the observation reduction: same result, content keys, corruption."""

import dataclasses

import numpy as np
import pytest

from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.geometry.sdf import signed_distance_grid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.planning import reduction
from wrt_drake.planning.nominal import nominal_observations
from wrt_drake.planning.reduction import reduce_observations, reduction_key
from wrt_drake.task.wrt_library import wrt_set

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("reduction_cache")]

SIGMA = np.array([0.05, 0.05, np.radians(30.0)])
FIELDS = ("labels", "representatives", "masks")


@pytest.fixture(scope="module")
def inputs():
    """Real nominal observations (the box's end touch on a small offset grid) and the three references."""
    spec = load_object("box")
    geometry = object_geometry(spec)
    grid = PoseGrid.around((0.0, 0.0, 0.0), SIGMA, shape=(15, 15, 9))
    wrt = next(w for w in wrt_set(spec, geometry) if w.kind == "info")
    nominal = nominal_observations(wrt, signed_distance_grid(geometry), grid.poses().reshape(-1, 3), use_cache=False)
    references = [Belief.gaussian(grid, SIGMA * f).p for f in (1.0, 0.2, 0.04)]
    assert len(np.unique(nominal.contact_mask)) > 2  # several contact sets: a non-trivial clustering
    return nominal, references


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    """An empty cache folder and an empty in-process memo for one test."""
    monkeypatch.setenv("WRT_DRAKE_CACHE", str(tmp_path))
    monkeypatch.setattr(reduction, "_MEMO", {})
    return tmp_path


def assert_same(a, b):
    for field in FIELDS:
        x, y = getattr(a, field), getattr(b, field)
        assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), field


def cache_files(folder):
    return sorted((folder / "reduced").iterdir())


def test_cached_result_equals_the_fresh_one(inputs, private_cache):
    nominal, refs = inputs
    fresh = reduce_observations(nominal, refs, use_cache=False)
    assert fresh.num_clusters > 1 and not (private_cache / "reduced").exists()
    first = reduce_observations(nominal, refs)                       # computed, written
    files = cache_files(private_cache)
    assert [f.name for f in files] == [reduction_key(nominal, refs) + ".npz"]  # no temporary left over
    reduction._MEMO.clear()
    from_disk = reduce_observations(nominal, refs)                   # read back
    from_memo = reduce_observations(nominal, refs)                   # the same object, not re-read
    assert from_memo is from_disk
    for result in (first, from_disk, from_memo):
        assert_same(result, fresh)
        assert not result.labels.flags.writeable                     # shared: read-only


def test_every_input_changes_the_key(inputs):
    nominal, refs = inputs
    key = reduction_key(nominal, refs)
    assert reduction_key(nominal, [r.copy() for r in refs]) == key
    assert reduction_key(nominal, refs, 0.01, cluster_distance=0.02) == key  # defaults spelt out
    tip = nominal.tip_location.copy()
    finite = np.argwhere(np.isfinite(tip))[0]
    tip[tuple(finite)] += 1e-9
    mask = nominal.contact_mask.copy()
    mask[0] ^= 1
    changed = [
        reduction_key(dataclasses.replace(nominal, tip_location=tip), refs),
        reduction_key(dataclasses.replace(nominal, tip_normal=nominal.tip_normal[::-1].copy()), refs),
        reduction_key(dataclasses.replace(nominal, contact_mask=mask), refs),
        reduction_key(nominal, [refs[0], refs[1], refs[2] * (1 + 1e-12)]),
        reduction_key(nominal, refs[:2]),
        reduction_key(nominal, refs, 0.02),
        reduction_key(nominal, refs, cluster_distance=0.03),
        reduction_key(nominal, refs, normal_weight=0.01),
        reduction_key(nominal, refs, bin_size=0.004),
    ]
    assert len(set(changed + [key])) == len(changed) + 1
    with pytest.raises(TypeError):
        reduction_key(nominal, refs, no_such_option=1.0)


def _stored(path, name):
    with np.load(path, allow_pickle=False) as data:
        return data[name]


def _valid_npz_with(path, **replace):
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    arrays.update(replace)
    np.savez(path, **arrays)


CORRUPTIONS = {
    "garbage": lambda p: p.write_bytes(b"not an npz file"),
    "empty": lambda p: p.write_bytes(b""),
    "truncated": lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
    "flipped byte": lambda p: p.write_bytes(
        (lambda b: b[:len(b) // 2] + bytes([b[len(b) // 2] ^ 0xFF]) + b[len(b) // 2 + 1:])(p.read_bytes())),
    "other key": lambda p: _valid_npz_with(p, key=np.array("0" * 32)),
    "missing array": lambda p: np.savez(p, key=_stored(p, "key")),
    "short labels": lambda p: _valid_npz_with(p, labels=_stored(p, "labels")[:-1]),
    "label out of range": lambda p: _valid_npz_with(p, labels=_stored(p, "labels") + 1000),
    "float labels": lambda p: _valid_npz_with(p, labels=_stored(p, "labels").astype(float)),
    "pickled object": lambda p: _valid_npz_with(p, masks=np.array([{"x": 1}], dtype=object)),
}


@pytest.mark.parametrize("corruption", sorted(CORRUPTIONS))
def test_a_corrupted_cache_file_is_recomputed(inputs, private_cache, corruption):
    nominal, refs = inputs
    fresh = reduce_observations(nominal, refs, use_cache=False)
    reduce_observations(nominal, refs)
    (path,) = cache_files(private_cache)
    CORRUPTIONS[corruption](path)
    reduction._MEMO.clear()
    assert_same(reduce_observations(nominal, refs), fresh)           # detected, recomputed, no crash
    reduction._MEMO.clear()
    assert reduction._decode(path, reduction_key(nominal, refs), nominal.size) is not None  # and rewritten
    assert_same(reduce_observations(nominal, refs), fresh)

"""Observation reduction for search (section IV-A.2).

The nominal observations of a WRT (one per canonical offset, about 24 000) are reduced to a few dozen
canonical observations:

1. **Clustering**: observations with different sets of sensors in contact are infinitely far apart; within
   one contact set, agglomerative (average-linkage) clustering on the distance ``sum_i |l_i - l'_i| +
   w_n angle(n_i, n'_i)`` over the fingertip contacts, cut at ``cluster_distance``. (For speed the members
   are first binned on a ``bin_size`` lattice of the fingertip locations; the bins are what is clustered.)
   Each cluster is represented by its most likely member under the diffuse belief.
2. **Pruning**: clusters whose probability is below ``min_probability`` under all three reference beliefs
   (the initial diffuse Gaussian, one with the deviations reduced to 1/5, and a focused one) are dropped;
   their offsets join the *rest* class, which search never branches on.

The result is a label per offset; a belief's probability of each canonical observation is the belief mass
of the cells whose offset carries that label.

The result is a deterministic function of the nominal observations, the reference beliefs and the options,
so :func:`reduce_observations` caches it on disk (an ``.npz`` keyed by a SHA-256 hash of all of them, see
:mod:`wrt_drake.cache`) and in memory; an unreadable or inconsistent cache file is recomputed.
"""

from __future__ import annotations

import inspect
import io
from dataclasses import dataclass

import numpy as np
import scipy
from scipy.cluster.hierarchy import fcluster, linkage

from wrt_drake.cache import atomic_write_bytes, cache_key, cache_path
from wrt_drake.planning.nominal import NominalObservations

REST = -1
_CACHE_VERSION = "reduced-v1"
_MEMO_SIZE = 64
_MEMO: dict[str, "ReducedObservations"] = {}  # key -> result (read-only arrays), most recent last


@dataclass(frozen=True)
class ReducedObservations:
    """``labels[offset]``: the canonical observation (cluster) of each offset, ``REST`` if pruned;
    ``representatives[c]``: the offset index standing for cluster c; ``masks[c]``: its contact set."""

    labels: np.ndarray
    representatives: np.ndarray
    masks: np.ndarray

    @property
    def num_clusters(self) -> int:
        return len(self.representatives)


def _features(nominal: NominalObservations, members: np.ndarray, normal_weight: float) -> np.ndarray:
    loc = nominal.tip_location[members].reshape(len(members), -1)
    nrm = nominal.tip_normal[members].reshape(len(members), -1)
    present = np.isfinite(loc).all(axis=0)
    # Angles are compared through unit vectors: |n - n'| ~ angle for small angles.
    return np.concatenate([loc[:, present], normal_weight * nrm[:, present]], axis=1)


def cluster_observations(nominal: NominalObservations, cluster_distance: float = 0.02, normal_weight: float = 0.02,
                         bin_size: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """Agglomerative clusters of the nominal observations: (labels per offset, contact mask per cluster)."""
    labels = np.full(nominal.size, REST, dtype=np.int64)
    masks = []
    for mask in np.unique(nominal.contact_mask):
        members = np.nonzero(nominal.contact_mask == mask)[0]
        features = _features(nominal, members, normal_weight)
        if features.shape[1] == 0 or len(members) == 1:
            labels[members] = len(masks)
            masks.append(mask)
            continue
        keys = np.floor(features / bin_size).astype(np.int64)
        _, bin_of, bin_counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        bin_of = bin_of.ravel()
        centres = np.zeros((len(bin_counts), features.shape[1]))
        np.add.at(centres, bin_of, features)
        centres /= bin_counts[:, None]
        if len(centres) == 1:
            groups = np.ones(1, dtype=np.int64)
        else:
            # Each feature block is a 3-vector per fingertip; the Euclidean metric on the stacked vector
            # bounds the sum of per-contact distances within a factor sqrt(#contacts).
            groups = fcluster(linkage(centres, method="average"), t=cluster_distance, criterion="distance")
        for g in np.unique(groups):
            labels[members[groups[bin_of] == g]] = len(masks)
            masks.append(mask)
    return labels, np.asarray(masks, dtype=np.int64)


def _reduce(nominal: NominalObservations, reference_beliefs: list[np.ndarray], min_probability: float,
            cluster_options: dict) -> ReducedObservations:
    """Uncached :func:`reduce_observations`."""
    labels, masks = cluster_observations(nominal, **cluster_options)
    count = len(masks)
    probs = np.stack([np.bincount(labels, weights=b.ravel(), minlength=count)[:count] for b in reference_beliefs])
    keep = np.nonzero(probs.max(axis=0) >= min_probability)[0]
    remap = np.full(count, REST, dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    new_labels = np.where(labels >= 0, remap[np.maximum(labels, 0)], REST)
    diffuse = reference_beliefs[0].ravel()
    representatives = np.array([np.nonzero(new_labels == c)[0][np.argmax(diffuse[new_labels == c])]
                                for c in range(len(keep))], dtype=np.int64)
    return ReducedObservations(labels=new_labels, representatives=representatives, masks=masks[keep])


def _array_parts(a: np.ndarray) -> list:
    """Hash parts fixing an array exactly: dtype, shape and its C-order bytes."""
    a = np.ascontiguousarray(a)
    return [a.dtype.str, list(a.shape), a.tobytes()]


def _resolved_options(cluster_options: dict) -> dict:
    """``cluster_options`` with :func:`cluster_observations`' defaults filled in (unknown names raise)."""
    bound = inspect.signature(cluster_observations).bind(None, **cluster_options)
    bound.apply_defaults()
    return {name: float(value) for name, value in bound.arguments.items() if name != "nominal"}


def reduction_key(nominal: NominalObservations, reference_beliefs: list[np.ndarray], min_probability: float = 0.01,
                  **cluster_options) -> str:
    """The cache key of :func:`reduce_observations`: a hash of every input that determines its result
    (the nominal observations' arrays, the reference beliefs, the options with their defaults filled in,
    the format version and scipy's version, whose linkage does the clustering)."""
    parts: list = [_CACHE_VERSION, scipy.__version__, repr(float(min_probability)),
                   _resolved_options(cluster_options), len(reference_beliefs)]
    for a in (nominal.offsets, nominal.arm_stop, nominal.contact_mask, nominal.tip_location, nominal.tip_normal):
        parts += _array_parts(a)
    for b in reference_beliefs:
        parts += _array_parts(np.asarray(b, dtype=np.float64))
    return cache_key(*parts)


def _encode(result: ReducedObservations, key: str) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, key=np.array(key), labels=result.labels, representatives=result.representatives,
                        masks=result.masks)
    return buffer.getvalue()


def _decode(path, key: str, size: int) -> ReducedObservations | None:
    """The result stored at ``path``, or None if it is missing, unreadable, for another key, or inconsistent
    (labels: ``size`` int64 in [REST, C); representatives and masks: C int64 each, offsets labelled with
    their own cluster)."""
    try:
        with open(path, "rb") as handle, np.load(handle, allow_pickle=False) as data:
            stored = str(data["key"])
            labels, reps, masks = data["labels"], data["representatives"], data["masks"]
    except Exception:  # noqa: BLE001 - whatever stops the file being read (truncation, bad CRC, bad header, ...)
        return None
    count = len(reps) if reps.ndim == 1 else -1
    valid = (stored == key and all(a.dtype == np.int64 for a in (labels, reps, masks))
             and labels.shape == (size,) and masks.shape == (count,)
             and np.all((labels >= REST) & (labels < count)) and np.all((reps >= 0) & (reps < size)))
    if not valid or not np.array_equal(labels[reps], np.arange(count)):
        return None
    return ReducedObservations(labels=labels, representatives=reps, masks=masks)


def _remember(key: str, result: ReducedObservations) -> ReducedObservations:
    for a in (result.labels, result.representatives, result.masks):
        a.setflags(write=False)  # shared by every caller with the same inputs
    _MEMO.pop(key, None)
    _MEMO[key] = result
    while len(_MEMO) > _MEMO_SIZE:
        _MEMO.pop(next(iter(_MEMO)))
    return result


def reduce_observations(nominal: NominalObservations, reference_beliefs: list[np.ndarray],
                        min_probability: float = 0.01, use_cache: bool = True,
                        **cluster_options) -> ReducedObservations:
    """Cluster, then prune the clusters unlikely under every reference belief (probabilities over the
    offsets, i.e. the belief of the object pose relative to where the WRT is instantiated).

    With ``use_cache`` the result is memoised in this process and cached on disk under
    :func:`reduction_key` (its arrays are then read-only); a cache file that cannot be read or does not
    match is recomputed and rewritten (atomically)."""
    if not use_cache:
        return _reduce(nominal, reference_beliefs, min_probability, cluster_options)
    key = reduction_key(nominal, reference_beliefs, min_probability, **cluster_options)
    if key in _MEMO:
        return _MEMO[key]
    path = cache_path("reduced", key, ".npz")
    result = _decode(path, key, nominal.size) if path.exists() else None
    if result is None:
        result = _reduce(nominal, reference_beliefs, min_probability, cluster_options)
        atomic_write_bytes(path, _encode(result, key))
    return _remember(key, result)

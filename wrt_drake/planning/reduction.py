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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage

from wrt_drake.planning.nominal import NominalObservations

REST = -1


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


def reduce_observations(nominal: NominalObservations, reference_beliefs: list[np.ndarray],
                        min_probability: float = 0.01, **cluster_options) -> ReducedObservations:
    """Cluster, then prune the clusters unlikely under every reference belief (probabilities over the
    offsets, i.e. the belief of the object pose relative to where the WRT is instantiated)."""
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

"""Belief layer: the pose grid, the belief over it, and the paper's observation and transition models
(section III-B, IV-A.1, IV-B). Pure numpy and numba; no pydrake."""

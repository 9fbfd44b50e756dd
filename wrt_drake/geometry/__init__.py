"""Geometry layer of the belief estimator (numpy/numba/libigl; no pydrake).

* :mod:`~wrt_drake.geometry.sdf` -- signed-distance grid phi_O of an object, in its frame O;
* :mod:`~wrt_drake.geometry.hand_points` -- BarrettHand surface samples, forward kinematics, swept paths;
* :mod:`~wrt_drake.geometry.penetration` -- d*(psi, w) over a grid of planar poses w, nearest faces;
* :mod:`~wrt_drake.geometry.point_tree` -- bounding-sphere octree of the swept points (branch and bound).
"""

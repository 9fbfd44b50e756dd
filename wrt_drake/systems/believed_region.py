"""BelievedRegion: the object's region under the current belief, for the executor's fast motion profile.

Input port ``belief`` (:class:`~wrt_drake.belief.grid.Belief`); output port ``object_region``
(:class:`~wrt_drake.task.free_motion.ObjectRegion`): the most probable cells holding ``execution.
free_motion_belief_mass`` of the belief, each a vertical cylinder of the object's horizontal radius about O's
origin (:func:`~wrt_drake.task.free_motion.believed_region`), up to its top. The executor reads it only when it
accepts a request, so it is computed once per action.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from wrt_drake.task.free_motion import believed_region, object_extent


class BelievedRegion(LeafSystem):
    """``belief`` -> ``object_region`` for an object whose vertices in O are ``vertices_O`` (see the module
    docstring)."""

    def __init__(self, vertices_O, mass: float, initial_belief):
        super().__init__()
        self._radius_m, self._top_m = object_extent(vertices_O)
        self._mass = float(mass)
        self._belief_port = self.DeclareAbstractInputPort("belief", AbstractValue.Make(initial_belief))
        self.DeclareAbstractOutputPort("object_region", lambda: AbstractValue.Make(None), self._calc_region)

    def _calc_region(self, context, output):
        belief = self._belief_port.Eval(context)
        output.set_value(believed_region(belief.grid.poses(), belief.p, belief.grid.spacing, self._radius_m,
                                         self._top_m, self._mass))

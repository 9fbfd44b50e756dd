"""Which stay/bump model ``Pr(w' | w, a)`` an object's estimator uses for one action.

An object's transition parameters may be fitted to its own records (:mod:`wrt_drake.belief.motion_fit`):
one :class:`~wrt_drake.belief.transition.BumpModel` for the object, and optionally one per *group* of actions,
the groups being either the WRTs (by name) or the contact types (:func:`contact_type`). A :class:`MotionModel`
holds them and picks the model of an action: its group's if that group was fitted, else the object's.
An object without fitted parameters keeps today's fixed ``BumpModel()`` (no MotionModel at all).

The grouping functions are shared by the fit and the estimator, so an action falls in the same group when
the parameters are fitted and when they are used.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from wrt_drake.belief.transition import BumpModel

#: How actions are grouped: one model per object, per WRT name or per contact type.
BY_OBJECT, BY_WRT, BY_CONTACT = "object", "wrt", "contact"
GROUPINGS = (BY_OBJECT, BY_WRT, BY_CONTACT)
#: Contact types: the arm's guarded move was stopped by a touch (``arm``), or only the closing fingers felt the
#: object (``fingers``).
ARM_CONTACT, FINGER_CONTACT = "arm", "fingers"


def contact_type(aspects_with_contacts: Iterable[str]) -> str:
    """The contact type of an action from the names of the observation aspects that felt something:
    :data:`ARM_CONTACT` if the arm aspect did (the hand ran into the object while moving), else
    :data:`FINGER_CONTACT` (only the fingers closing onto it)."""
    return ARM_CONTACT if "arm" in set(aspects_with_contacts) else FINGER_CONTACT


def group_key(by: str, wrt_name: str, aspects_with_contacts: Iterable[str]) -> str:
    """The group an action belongs to under grouping ``by`` (see the module docstring)."""
    if by == BY_WRT:
        return wrt_name
    if by == BY_CONTACT:
        return contact_type(aspects_with_contacts)
    if by == BY_OBJECT:
        return BY_OBJECT
    raise ValueError(f"unknown grouping {by!r}; choose from {', '.join(GROUPINGS)}")


@dataclass(frozen=True)
class MotionModel:
    """The object's fitted model ``default`` and, under grouping ``by``, the models of the groups fitted on
    their own (``groups``: group key -> BumpModel; groups not listed use ``default``)."""

    default: BumpModel
    by: str = BY_OBJECT
    groups: Mapping[str, BumpModel] = field(default_factory=dict)

    def __post_init__(self):
        if self.by not in GROUPINGS:
            raise ValueError(f"unknown grouping {self.by!r}; choose from {', '.join(GROUPINGS)}")

    def bump_for(self, wrt_name: str, aspects_with_contacts: Iterable[str] = ()) -> BumpModel:
        """The model of an action of WRT ``wrt_name`` whose observation felt something in the aspects named."""
        if not self.groups:
            return self.default
        return self.groups.get(group_key(self.by, wrt_name, aspects_with_contacts), self.default)


def bump_model_from(parameters) -> BumpModel:
    """A :class:`BumpModel` from anything with its five fields (e.g. an object file's ``BumpParameters``)."""
    return BumpModel(p_bump=float(parameters.p_bump), sigma_stay=float(parameters.sigma_stay),
                     sigma_bump=float(parameters.sigma_bump),
                     metres_per_unit_force=float(parameters.metres_per_unit_force),
                     radians_per_unit_torque=float(parameters.radians_per_unit_torque))


def motion_model_from(object_motion) -> MotionModel | None:
    """The :class:`MotionModel` of an object's fitted motion (``ObjectSpec.motion``:
    :class:`~wrt_drake.objects.motion.ObjectMotion`); None for an object without one."""
    if object_motion is None:
        return None
    return MotionModel(default=bump_model_from(object_motion.default), by=object_motion.by,
                       groups={key: bump_model_from(p) for key, p in object_motion.groups})

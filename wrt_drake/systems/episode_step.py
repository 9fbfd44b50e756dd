"""One decision of an episode, as a dataclass, and its record (the dict a results file holds).

:class:`EpisodeStep` is what the decision procedure system logs and what an episode returns; JSON is made only
at the file boundary, by :meth:`EpisodeStep.to_record` (and read back by :meth:`EpisodeStep.from_record`).
The record's keys, in this order (units SI, angles in radians):

``step, wrt, kind, final, risk, [in_place], map_pose, reason, selection_time_s, grid_spacing, [outcome],
[message], [true_pose_before, true_pose_after], [predicted_risk, search_value], [contacts]``

- ``step`` the request id (0-based), ``wrt`` / ``kind`` the WRT chosen and its kind, ``final`` whether it is the
  final grasp (a lift), ``risk`` the goal's risk ``rho(tau*(w_hat(b)), b)`` when it was chosen;
- ``in_place`` (present only when true): the final grasp lifts the grasp the hand already holds;
- ``map_pose``: the MAP pose ``w_hat = [x_m, y_m, theta_rad]`` the WRT was instantiated at; ``reason``: why
  the procedure chose it; ``selection_time_s``: the wall time the choice took; ``grid_spacing``: the belief's
  cell size ``[m, m, rad]``;
- ``outcome`` / ``message`` (present only when the action did not complete): ``outcome`` is ``unreachable``
  (with the executor's ``message``) or, for an action that ended the episode, the executor's message;
- ``true_pose_before`` / ``true_pose_after`` (present once the action ran; simulation only, NaN on a real
  robot): the object's true planar pose ``[x_m, y_m, theta_rad]`` around the action;
- ``predicted_risk`` / ``search_value`` (present when a lookahead search chose the WRT): the search's prediction
  of the risk the estimator will report after the action (the chosen WRT's depth-1 value,
  :attr:`~wrt_drake.planning.search.SearchResult.predicted_risk`) and its value ``rho_D`` at the search's depth.
- ``contacts`` (present once the action ran with an observation): the contacts the state estimator was given
  for the action, in the observation's order (every aspect's, so a sensor felt by the arm and again by its
  finger is listed twice): ``[{aspect, sensor, p_W: [x, y, z] m, n_W: [x, y, z]}, ...]``, what the motion
  model is fitted with (:mod:`wrt_drake.belief.motion_fit`); empty when nothing was felt.

Keys in brackets are omitted when absent, as are ``selection_time_s``, ``grid_spacing`` and ``contacts`` in
records older than those fields (read as None).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

#: The record's keys, in the order :meth:`EpisodeStep.to_record` writes them.
RECORD_KEYS = ("step", "wrt", "kind", "final", "risk", "in_place", "map_pose", "reason", "selection_time_s",
               "grid_spacing", "outcome", "message", "true_pose_before", "true_pose_after",
               "predicted_risk", "search_value", "contacts")
REQUIRED_KEYS = ("step", "wrt", "kind", "final", "risk", "map_pose", "reason")
#: ``outcome`` of an action the executor found unreachable (nothing moved; the procedure chooses again).
UNREACHABLE = "unreachable"


@dataclass(frozen=True)
class EpisodeStep:
    """One decision and what became of it (see the module docstring for every field)."""

    step: int
    wrt: str
    kind: str
    final: bool
    risk: float
    map_pose: list
    reason: str
    in_place: bool = False
    selection_time_s: float | None = None
    grid_spacing: list | None = None
    outcome: str | None = None
    message: str | None = None
    true_pose_before: list | None = None
    true_pose_after: list | None = None
    predicted_risk: float | None = None
    search_value: float | None = None
    contacts: list | None = None

    @property
    def executed(self) -> bool:
        """Whether the action counts as executed (a WRT found unreachable moved nothing)."""
        return self.outcome != UNREACHABLE

    def with_changes(self, **changes) -> "EpisodeStep":
        return replace(self, **changes)

    def to_record(self) -> dict:
        """The record (see the module docstring): the keys in :data:`RECORD_KEYS` order, absent ones left out."""
        record = {}
        for key in RECORD_KEYS:
            value = getattr(self, key)
            if key == "in_place":
                if value:
                    record[key] = True
            elif value is not None:
                record[key] = value
        return record

    @staticmethod
    def from_record(record: dict) -> "EpisodeStep":
        """The step a record describes; a missing required key or an unknown key raises ValueError naming it."""
        missing = [key for key in REQUIRED_KEYS if key not in record]
        unknown = sorted(set(record) - set(RECORD_KEYS))
        if missing or unknown:
            problems = ([f"missing {', '.join(missing)}"] if missing else []) + \
                       ([f"unknown {', '.join(unknown)}"] if unknown else [])
            raise ValueError(f"not an episode step record ({'; '.join(problems)}): {record!r}")
        return EpisodeStep(**record)


#: Decimal places of a recorded contact's location (m: 10 um) and normal.
CONTACT_DECIMALS = 5


def contact_records(contacts) -> list[dict]:
    """The compact record of :class:`~wrt_drake.task.observation.Contact` readings (see the module docstring):
    aspect name, sensor, location and normal, rounded to :data:`CONTACT_DECIMALS`. ``contacts`` holds
    ``(aspect_name, contact)`` pairs."""
    return [{"aspect": aspect, "sensor": contact.sensor,
             "p_W": [round(float(v), CONTACT_DECIMALS) for v in contact.p_W],
             "n_W": [round(float(v), CONTACT_DECIMALS) for v in contact.n_W]} for aspect, contact in contacts]


def observation_contact_records(observation) -> list[dict] | None:
    """:func:`contact_records` of every contact an observation holds, in the order the state estimator reads
    them (``Observation.contacts``: aspect by aspect); None without an observation."""
    if observation is None:
        return None
    return contact_records((aspect.name, contact) for aspect in observation.aspects for contact in aspect.contacts)


def executed_actions(steps) -> int:
    """Actions executed among ``steps`` (a WRT found unreachable, which moved nothing, does not count)."""
    return sum(1 for step in steps if step.executed)

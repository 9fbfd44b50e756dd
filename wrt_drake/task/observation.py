"""The observation ``o = <phi, c, psi>`` produced by executing one world relative trajectory.

Section IV-A of the paper: a WRT is executed in two phases, the arm motion (until a contact is felt anywhere
on the hand, or the trajectory completes) and then each of the three fingers closing (until it feels a
contact, or is fully closed). Each of these four motions is an *aspect* of the observation with its own
final configuration ``phi``, contact readings ``c`` and swept path ``psi``, all from proprioception and the
tactile sensors, never from the simulator's ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ARM_ASPECT = "arm"
FINGER_ASPECTS = ("f1", "f2", "f3")


@dataclass(frozen=True)
class Contact:
    """One sensed contact.

    ``kind`` is ``"fingertip_ft"`` (a 6-axis force/torque sensor: the location and normal are estimated
    from the wrench) or ``"pad"`` (a binary pad: reported at the pad centre with the pad's normal; the
    observation model measures it from the pad's whole sensing surface, see
    :mod:`wrt_drake.belief.observation_model`).
    ``p_W`` is the contact location in world, ``n_W`` the unit contact normal pointing out of the object
    (into the hand), ``force`` the magnitude in newtons (NaN where the sensor cannot measure it), ``time``
    when it was read (s; NaN if unknown).
    """

    sensor: str
    kind: str
    p_W: np.ndarray
    n_W: np.ndarray
    force: float = float("nan")
    time: float = float("nan")

    def to_dict(self) -> dict:
        return {"sensor": self.sensor, "kind": self.kind, "p_W": [float(v) for v in self.p_W],
                "n_W": [float(v) for v in self.n_W],
                "force": None if np.isnan(self.force) else float(self.force),
                "time": None if np.isnan(self.time) else float(self.time)}

    @staticmethod
    def from_dict(data: dict) -> "Contact":
        force, time = data.get("force"), data.get("time")
        return Contact(sensor=data["sensor"], kind=data["kind"], p_W=np.asarray(data["p_W"], dtype=float),
                       n_W=np.asarray(data["n_W"], dtype=float),
                       force=float("nan") if force is None else float(force),
                       time=float("nan") if time is None else float(time))


@dataclass(frozen=True)
class Aspect:
    """One of the four motions of a WRT execution: the arm, or one finger.

    ``X_WH_path`` (N, 4, 4): the hand poses swept (for a finger aspect the hand is still, so N = 1);
    ``hand_q_path`` (N, 8): hand joint angles along the sweep, in :data:`HAND_JOINT_ORDER` order;
    ``contacts``: what the sensors of this aspect felt when the motion stopped (for the arm aspect: any
    sensor on the hand; for a finger: that finger's sensors); ``stopped_by_contact``: the motion ended on a
    contact rather than by completing (arm) or closing fully (finger).
    """

    name: str
    X_WH_path: np.ndarray
    hand_q_path: np.ndarray
    contacts: tuple[Contact, ...]
    stopped_by_contact: bool

    @property
    def X_WH_final(self) -> np.ndarray:
        return self.X_WH_path[-1]

    @property
    def hand_q_final(self) -> np.ndarray:
        return self.hand_q_path[-1]


@dataclass(frozen=True)
class Observation:
    """``<phi, c, psi>`` for every aspect of one executed WRT, plus bookkeeping.

    ``wrt_name`` is the WRT executed and ``X_WO_assumed`` the object pose it was instantiated at.
    ``arm_q_final`` is the final arm configuration (joint angles for the WAM, gantry coordinates for the
    floating hand).
    """

    wrt_name: str
    X_WO_assumed: np.ndarray
    aspects: tuple[Aspect, ...]
    arm_q_final: np.ndarray
    notes: tuple[str, ...] = field(default_factory=tuple)

    def aspect(self, name: str) -> Aspect:
        for aspect in self.aspects:
            if aspect.name == name:
                return aspect
        raise KeyError(f"observation has no aspect {name!r}")

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """Every contact of every aspect (a sensor may appear in several aspects)."""
        return tuple(c for a in self.aspects for c in a.contacts)

    @property
    def any_contact(self) -> bool:
        return any(a.contacts for a in self.aspects)

    def contacts_by_sensor(self) -> dict[str, Contact]:
        """The last reading of each sensor that felt something."""
        readings: dict[str, Contact] = {}
        for contact in self.contacts:
            readings[contact.sensor] = contact
        return readings

    def summary(self) -> dict:
        """JSON-ready digest: which sensors felt what, per aspect."""
        return {a.name: {"stopped_by_contact": a.stopped_by_contact,
                         "contacts": [c.to_dict() for c in a.contacts],
                         "path_samples": int(len(a.X_WH_path))} for a in self.aspects}


@dataclass(frozen=True)
class TactileFrame:
    """What every tactile sensor reports at one instant: the contacts currently felt.

    ``contacts`` holds one :class:`Contact` per sensor that is in contact (sensors not in contact are
    absent). ``finger_of`` maps a sensor name to its finger aspect (``"f1"``..``"f3"``) or ``None`` (palm).
    """

    time: float
    contacts: tuple[Contact, ...]
    finger_of: dict

    def any_contact(self) -> bool:
        return bool(self.contacts)

    def finger_contacts(self, finger: str) -> tuple[Contact, ...]:
        return tuple(c for c in self.contacts if self.finger_of.get(c.sensor) == finger)

    def sensor_names(self) -> list[str]:
        return [c.sensor for c in self.contacts]

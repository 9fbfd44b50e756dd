"""TactileSensorSystem: the plant's ContactResults turned into what the hand's sensors report.

Sensor model (the paper's robot, section IV):

* a **fingertip 6-axis force/torque sensor** feels every contact on its fingertip body. From the net
  wrench it reports contact yes/no (``|F| > threshold``), the contact location (the force-weighted centroid of
  the contact points, which is what intrinsic contact sensing recovers from a single contact), the normal
  (direction of the net force on the fingertip, i.e. the object's outward surface normal plus friction tilt)
  and the force magnitude. Location and normal get seeded Gaussian noise.
* a **binary pad** says only "contact somewhere on me": on when the force on its geometry exceeds a
  threshold; it is reported at the pad centre with normal ``-n_pad`` (the object's surface faces the pad).
* **unsensed** geometry (palm sides, knuckles, the arm) reports nothing, though its contacts still push.

Noise is drawn from ``numpy.random.default_rng((seed, tick))`` with ``tick = round(t / period)``, so a
reading is a pure function of the seed and the time: re-evaluating the port never changes it, and two runs
with the same seed feel the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue, List, Value
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from wrt_drake.task.observation import Contact, TactileFrame

FINGERTIP_FT = "fingertip_ft"
PAD = "pad"


@dataclass(frozen=True)
class SensorSite:
    """One tactile sensor bound to the plant: its geometries, body and pad geometry in the body frame."""

    name: str
    kind: str
    finger: str | None
    body_index: int
    geometry_ids: frozenset
    p_BC: np.ndarray
    n_B: np.ndarray


@dataclass(frozen=True)
class NoiseModel:
    """Seeded sensor noise: fingertip location sigma (m) and normal sigma (rad), contact thresholds (N)."""

    location_sigma: float = 0.0
    normal_sigma: float = 0.0
    fingertip_threshold: float = 0.3
    pad_threshold: float = 0.3
    seed: int = 0
    period: float = 0.004


def perturb_direction(n: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Tilt unit vector ``n`` by a Gaussian angle (std ``sigma``) about a uniformly random perpendicular axis."""
    if sigma <= 0:
        return n
    # An orthonormal pair (u, v) perpendicular to n.
    if abs(n[0]) < 0.9:
        u = np.array([0.0, n[2], -n[1]])
    else:
        u = np.array([-n[2], 0.0, n[0]])
    u /= np.sqrt(u @ u)
    v = np.array([n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]])
    phi = rng.uniform(0.0, 2.0 * np.pi)
    angle = rng.normal(0.0, sigma)
    # Rotating n by ``angle`` about an axis perpendicular to it moves it toward direction t in the (u, v) plane.
    t = np.cos(phi) * u + np.sin(phi) * v
    return np.cos(angle) * n + np.sin(angle) * t


def _collect_wrenches(contact_results: ContactResults, geometry_to_site: dict):
    """Per sensor: the list of (p_WC, f_W) forces the world applies to that sensor's geometry, in the order
    of the contacts in ``contact_results``.

    A contact's force and point are read only if it touches a sensor's geometry (most contacts are the
    object's with the table, or with unsensed geometry), which keeps this cheap at every control tick.
    """
    forces: dict[str, list] = {}

    def add(p_WC, f, signed_sites):
        for site, sign in signed_sites:
            if site is not None:
                forces.setdefault(site.name, []).append((p_WC, sign * f))

    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        pair = info.point_pair()
        site_A, site_B = geometry_to_site.get(pair.id_A), geometry_to_site.get(pair.id_B)
        if site_A is not None or site_B is not None:  # the force is the one on B
            add(np.asarray(info.contact_point()), np.asarray(info.contact_force()), ((site_A, -1.0), (site_B, 1.0)))
    for i in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        site_M, site_N = geometry_to_site.get(surface.id_M()), geometry_to_site.get(surface.id_N())
        if site_M is not None or site_N is not None:  # the force is the one on M
            add(np.asarray(surface.centroid()), np.asarray(info.F_Ac_W().translational()),
                ((site_M, 1.0), (site_N, -1.0)))
    return forces


def read_sensors(sites: list[SensorSite], forces: dict, X_WB_of, noise: NoiseModel, time: float) -> TactileFrame:
    """The :class:`TactileFrame` for per-sensor contact forces ``forces`` (see :func:`_collect_wrenches`).

    ``X_WB_of(body_index)`` returns the 4x4 pose of a body in world (for pad centres and normals).
    """
    tick = int(round(time / noise.period))
    rng = np.random.default_rng((noise.seed, tick))
    contacts = []
    for site in sites:
        site_forces = forces.get(site.name)
        if not site_forces:
            continue
        f_net = np.sum([f for _, f in site_forces], axis=0)
        magnitude = float(np.linalg.norm(f_net))
        if site.kind == FINGERTIP_FT:
            if magnitude <= noise.fingertip_threshold:
                continue
            weights = np.array([np.linalg.norm(f) for _, f in site_forces])
            p_WC = np.sum([w * p for w, (p, _) in zip(weights, site_forces)], axis=0) / weights.sum()
            n_W = f_net / magnitude
            p_WC = p_WC + rng.normal(0.0, noise.location_sigma, 3) if noise.location_sigma > 0 else p_WC
            n_W = perturb_direction(n_W, noise.normal_sigma, rng)
            contacts.append(Contact(sensor=site.name, kind=FINGERTIP_FT, p_W=p_WC, n_W=n_W, force=magnitude,
                                    time=time))
        else:
            if magnitude <= noise.pad_threshold:
                continue
            X_WB = X_WB_of(site.body_index)
            p_WC = X_WB[:3, :3] @ site.p_BC + X_WB[:3, 3]
            n_W = -(X_WB[:3, :3] @ site.n_B)
            contacts.append(Contact(sensor=site.name, kind=PAD, p_W=p_WC, n_W=n_W, time=time))
    finger_of = {site.name: site.finger for site in sites}
    return TactileFrame(time=time, contacts=tuple(contacts), finger_of=finger_of)


class TactileSensorSystem(LeafSystem):
    """ContactResults + body poses in, a :class:`TactileFrame` out.

    Input ports: ``contact_results`` (ContactResults), ``body_poses`` (list of RigidTransform, the plant's
    ``body_poses`` output). Output port: ``tactile`` (TactileFrame).
    """

    def __init__(self, sites: list[SensorSite], noise: NoiseModel):
        super().__init__()
        self._sites = list(sites)
        self._noise = noise
        self._geometry_to_site = {g: s for s in self._sites for g in s.geometry_ids}
        self._contact_port = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._poses_port = self.DeclareAbstractInputPort("body_poses", Value[List[RigidTransform]]())
        empty = TactileFrame(time=0.0, contacts=(), finger_of={s.name: s.finger for s in self._sites})
        self.DeclareAbstractOutputPort("tactile", lambda: AbstractValue.Make(empty), self._calc_tactile)

    @property
    def sites(self) -> list[SensorSite]:
        return self._sites

    def _calc_tactile(self, context, output):
        contact_results = self._contact_port.Eval(context)
        forces = _collect_wrenches(contact_results, self._geometry_to_site)
        if not forces:
            frame = TactileFrame(time=context.get_time(), contacts=(),
                                 finger_of={s.name: s.finger for s in self._sites})
        else:
            body_poses = self._poses_port.Eval(context)
            frame = read_sensors(self._sites, forces, lambda index: body_poses[index].GetAsMatrix4(),
                                 self._noise, context.get_time())
        output.set_value(frame)

"""The simulated robot's world, which may differ from the one the controller assumes: a stand-in for a lab.

A :class:`WorldPerturbation` says how the world behind the bus (the :class:`~wrt_drake.hardware.sim_driver.SimDriver`'s
plant and sensors) departs from the nominal model that the estimator, the decision procedure and the executor keep.
:meth:`WorldPerturbation.draw` turns it into one trial's :class:`WorldDraw` from that trial's seed, and the
driver applies the draw to its own scenario and object only (:meth:`WorldDraw.driver_scenario`,
:meth:`WorldDraw.driver_object`); the controller's station is built from the unchanged ones.

The named worlds (:data:`WORLDS`):

* ``nominal``: no change. Through the bus it reproduces the direct simulation exactly (see
  :mod:`wrt_drake.hardware.lockstep`).
* ``lab``: what the issue asks of a lab-like world,

  - contact model ``hydroelastic_with_fallback``: the objects are compliant hydroelastic (``<drake:compliant_hydroelastic/>``,
    modulus ``hydroelastic_modulus_pa``) and the hand's and the WAM's collision shapes rigid hydroelastic, so every
    contact between the hand and the object (what the tactile sensors feel) is a hydroelastic contact surface; the
    table is built by the station with point-contact properties only (it has no hydroelastic representation), so
    strict ``hydroelastic`` refuses the object-table pair and its contacts fall back to point contact;
  - the object's Coulomb friction ``mu`` (static and dynamic) scaled by a factor ``s_mu ~ U[0.7, 1.3]`` (the table's
    ``mu`` is the object's in the station, so the object-table friction is exactly ``s_mu mu``; against the hand,
    whose ``mu_H = 0.8``, Drake combines ``2 mu mu_H / (mu + mu_H)``);
  - the object's mass scaled by ``s_m ~ U[0.7, 1.3]`` at uniform density (the inertia about the centre of mass
    scales by ``s_m`` too, the centre of mass stays);
  - the fingertip sensors' noise doubled (``fingertip_location_sigma_m`` and ``fingertip_normal_sigma_deg`` x 2);
  - 10 ms of latency on the status path (robot -> controller: every status channel, joints, fingertip wrenches and
    contacts alike), none on the command path. The driver's streams leave on its ticks (the plant step ``h``), so a
    latency ``L`` holds each status message ``ceil(L / h)`` ticks, never less than ``L``: at ``h = 4 ms``, 3 ticks =
    12 ms. The messages keep their timestamps (the time they were measured), as a real robot's do.

One seed drives every draw: ``s_mu`` then ``s_m`` from ``numpy.random.default_rng`` on the trial's episode seed with
its own spawn key (:data:`WORLD_STREAM`), a stream independent of the sensor noise's, which also derives from that seed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.scenario import CONTACT_MODELS, Scenario

#: The spawn key of the world's random stream (an arbitrary constant: "world" in ASCII).
WORLD_STREAM = 0x776F726C64
#: Tolerance when counting whole ticks in a latency (a latency of exactly k ticks is k ticks).
_TICK_SLACK = 1e-9


class WorldError(ValueError):
    """A world that cannot be built (unknown name, a bad range); the message names it."""


@dataclass(frozen=True)
class WorldDraw:
    """One trial's world: the factors drawn from a :class:`WorldPerturbation` and the fixed changes it makes.

    ``contact_model``: the driver's plant contact model (None: the scenario's own); ``friction_scale`` and
    ``mass_scale``: the object's Coulomb friction and mass are multiplied by these; ``sensor_noise_scale``: the
    fingertip noise sigmas are multiplied by it; ``status_latency_s``: how long every status message is held.
    """

    world: str = "nominal"
    contact_model: str | None = None
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    sensor_noise_scale: float = 1.0
    status_latency_s: float = 0.0

    @property
    def is_nominal(self) -> bool:
        """Whether the driver's world is the controller's (nothing changed)."""
        return (self.contact_model is None and self.friction_scale == 1.0 and self.mass_scale == 1.0
                and self.sensor_noise_scale == 1.0 and self.status_latency_s == 0.0)

    def status_delay_ticks(self, period_s: float) -> int:
        """Whole ticks of ``period_s`` each status message is held: ``ceil(status_latency_s / period_s)``."""
        return max(0, math.ceil(self.status_latency_s / period_s - _TICK_SLACK))

    def driver_scenario(self, scenario: Scenario) -> Scenario:
        """The driver's scenario: the contact model and the sensor noise of this world, the rest unchanged."""
        plant = scenario.plant if self.contact_model is None else \
            dataclasses.replace(scenario.plant, contact_model=self.contact_model)
        sensors = dataclasses.replace(
            scenario.sensors,
            fingertip_location_sigma_m=scenario.sensors.fingertip_location_sigma_m * self.sensor_noise_scale,
            fingertip_normal_sigma_deg=scenario.sensors.fingertip_normal_sigma_deg * self.sensor_noise_scale)
        return scenario.with_changes(plant=plant, sensors=sensors)

    def driver_object(self, spec: ObjectSpec) -> ObjectSpec:
        """The object in the driver's world: friction and mass scaled (geometry, hence the density's shape, kept)."""
        if self.friction_scale == 1.0 and self.mass_scale == 1.0:
            return spec
        return dataclasses.replace(spec, friction=spec.friction * self.friction_scale,
                                   mass_kg=spec.mass_kg * self.mass_scale)

    def to_record(self, period_s: float) -> dict:
        """The draw as a record's ``world_draw`` field (with the status delay in ticks of ``period_s``)."""
        return dataclasses.asdict(self) | {"status_delay_ticks": self.status_delay_ticks(period_s)}

    def describe(self, period_s: float) -> str:
        """One line for a terminal."""
        if self.is_nominal:
            return f"world {self.world}: the controller's model"
        return (f"world {self.world}: contact {self.contact_model or 'as the scenario'}, friction x"
                f"{self.friction_scale:.3f}, mass x{self.mass_scale:.3f}, sensor noise x{self.sensor_noise_scale:g}, "
                f"status latency {self.status_latency_s * 1e3:g} ms ({self.status_delay_ticks(period_s)} tick(s) of "
                f"{period_s * 1e3:g} ms)")


@dataclass(frozen=True)
class WorldPerturbation:
    """How the simulated robot's world may depart from the nominal one (see the module docstring).

    ``friction_scale`` and ``mass_scale``: ``(low, high)`` ranges of the factors, drawn uniformly per trial (a
    range with ``low == high`` is that factor, drawn from nothing); the other fields are fixed changes, as in
    :class:`WorldDraw`."""

    name: str
    contact_model: str | None = None
    friction_scale: tuple[float, float] = (1.0, 1.0)
    mass_scale: tuple[float, float] = (1.0, 1.0)
    sensor_noise_scale: float = 1.0
    status_latency_s: float = 0.0

    def __post_init__(self):
        if self.contact_model is not None and self.contact_model not in CONTACT_MODELS:
            raise WorldError(f"world {self.name}: unknown contact model {self.contact_model!r}; choose from "
                             f"{', '.join(CONTACT_MODELS)}")
        for what, (low, high) in (("friction_scale", self.friction_scale), ("mass_scale", self.mass_scale)):
            if not 0.0 < low <= high or not math.isfinite(high):
                raise WorldError(f"world {self.name}: {what} must be a range 0 < low <= high, got ({low}, {high})")
        if not 0.0 <= self.sensor_noise_scale < math.inf:
            raise WorldError(f"world {self.name}: sensor_noise_scale must be >= 0, got {self.sensor_noise_scale}")
        if not 0.0 <= self.status_latency_s < math.inf:
            raise WorldError(f"world {self.name}: status_latency_s must be >= 0 s, got {self.status_latency_s}")

    def draw(self, seed: int) -> WorldDraw:
        """This world for the trial whose episode seed is ``seed``: ``s_mu``, then ``s_m``, uniform in their ranges
        (see the module docstring for the stream)."""
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(WORLD_STREAM,)))

        def uniform(low, high):
            return float(low) if low == high else float(rng.uniform(low, high))

        return WorldDraw(world=self.name, contact_model=self.contact_model,
                         friction_scale=uniform(*self.friction_scale), mass_scale=uniform(*self.mass_scale),
                         sensor_noise_scale=float(self.sensor_noise_scale),
                         status_latency_s=float(self.status_latency_s))


#: The named worlds (see the module docstring).
WORLDS: dict[str, WorldPerturbation] = {
    "nominal": WorldPerturbation("nominal"),
    "lab": WorldPerturbation("lab", contact_model="hydroelastic_with_fallback", friction_scale=(0.7, 1.3),
                             mass_scale=(0.7, 1.3), sensor_noise_scale=2.0, status_latency_s=0.010),
}
NOMINAL = "nominal"


def world(name: str) -> WorldPerturbation:
    """The named world; :class:`WorldError` naming the known ones otherwise."""
    if name not in WORLDS:
        raise WorldError(f"unknown world {name!r}; choose from {', '.join(WORLDS)}")
    return WORLDS[name]

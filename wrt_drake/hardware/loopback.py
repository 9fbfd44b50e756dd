"""The whole hardware path in one process: controller + hardware interface and the sim-driver on one ``memq://`` bus.

A :class:`Loopback` is an in-process bus with simulated robots behind it: ``Loopback(url).station(scenario)``
builds a :class:`~wrt_drake.hardware.sim_driver.SimDriver` for the scenario on that bus and the hardware station
with it as its ``simulated_robot`` (:func:`~wrt_drake.hardware.interface.build_hardware_station`), whose
simulator advances both in lockstep (:mod:`wrt_drake.hardware.lockstep`, which says why the loopback reproduces
the direct simulation exactly). Pass ``make_station=loopback.station`` to
:func:`wrt_drake.systems.closed_loop.run_episode`, or ``station=loopback.station(scenario)`` to a
:class:`~wrt_drake.systems.station_runner.StationRunner`. ``station(scenario, world=draw)`` puts a perturbed world
(:mod:`wrt_drake.hardware.world`) behind the bus: the driver simulates it, the station keeps the nominal model.
:meth:`Loopback.close` forgets the bus and its drivers (a campaign worker makes one loopback per trial).
"""

from __future__ import annotations

from wrt_drake.hardware.interface import HardwareStation, build_hardware_station, release_lcm, shared_lcm
from wrt_drake.hardware.sim_driver import SimDriver
from wrt_drake.hardware.world import WorldDraw
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.scenario import Scenario
from wrt_drake.systems.station import load_scenario_object

DEFAULT_URL = "memq://wrt_drake_loopback"


class Loopback:
    """An in-process ``memq://`` bus (``lcm``, shared with everything on ``url`` in this process) and the
    simulated robots built behind it (``drivers``, oldest first)."""

    def __init__(self, url: str = DEFAULT_URL):
        if not url.startswith("memq://"):
            raise ValueError(f"the in-process loopback needs a memq:// URL, got {url!r}")
        self.url = url
        self.lcm = shared_lcm(url)
        self.drivers: list[SimDriver] = []

    def station(self, scenario: Scenario, object_spec: ObjectSpec | None = None,
                world: WorldDraw | None = None) -> HardwareStation:
        """The hardware station for ``scenario`` (``hardware: true`` on this bus's URL) with a simulated robot
        for the same scenario behind the bus, in ``world`` (default: the scenario's own)."""
        if not scenario.hardware or scenario.lcm_url != self.url:
            raise ValueError(f"the loopback on {self.url} runs hardware scenarios on that bus; this one has hardware: "
                             f"{str(scenario.hardware).lower()}, lcm_url: {scenario.lcm_url}")
        spec = object_spec or load_scenario_object(scenario)
        driver = SimDriver(scenario.with_changes(hardware=False), self.lcm, object_spec=spec, world=world)
        self.drivers.append(driver)
        return build_hardware_station(scenario, object_spec=spec, lcm=self.lcm, simulated_robot=driver)

    def close(self):
        """Forget the drivers and the bus: the next ``shared_lcm(url)`` in this process is a new, empty bus
        (every subscription made on this one, by the stations and drivers built on it, goes with it)."""
        self.drivers.clear()
        release_lcm(self.url, self.lcm)

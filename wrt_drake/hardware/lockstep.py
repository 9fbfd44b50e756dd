"""Lockstep: the controller's simulator and an in-process simulated robot advanced tick by tick across the bus.

In the single-diagram simulation, at every tick ``t = k h`` (``h`` the plant step) Drake first applies the
unrestricted updates (the executor reads the plant state ``x(t)`` and chooses its command) and then the
discrete updates (the plant and its drivers step with that new command). The lockstep does the same across
the bus: the controller advances past ``t`` (its updates at ``t``, having received the status of ``x(t)``),
publishes the resulting command at once (a forced publish, besides the periodic one), :meth:`Lockstep.exchange`
handles the bus and copies the newest message into every subscriber on both sides (``ExecuteForcedEvents``),
then the simulated robot advances past ``t`` (the plant steps with that command; its command decoder samples
and holds the newest command at each tick, as a servo loop does, which is also where the executor's update
sits in the single diagram) and publishes the resulting status at once, which the next exchange hands to the
controller before its updates at ``t + h`` (also when the runner stops between two ticks). The safety
filter's command state is a discrete update, so it passes the new command on within the same tick. No
latency is added on either path, so the same seed gives the same contacts, observations, beliefs, decisions
and grasp.

The controller's monitor (``Simulator.set_monitor``) is called after each whole tick, once both sides have
advanced, so that it sees the simulated robot's state at the controller's time.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import EventStatus


class Lockstep:
    """Advances the simulated robot (a :class:`~wrt_drake.hardware.sim_driver.SimDriver`) and the controller's
    simulator tick by tick (see the module docstring). ``driver_running = False`` stops the robot side (its
    streams go silent) while the controller goes on."""

    def __init__(self, driver, station):
        self.driver = driver
        self.station = station
        self.period = driver.scenario.plant.time_step
        if abs(station.scenario.lcm_interface.command_period_s - self.period) > 1e-12:
            raise ValueError("the loopback needs lcm_interface.command_period_s equal to plant.time_step "
                             f"({station.scenario.lcm_interface.command_period_s} != {self.period})")
        self.driver_running = True
        self._counts = {name: 0 for name in (*station.subscribers, *driver.subscribers)}
        self._absorbed: dict = {}
        for name in self._counts:
            driver.lcm.Subscribe(name, lambda data, name=name: self._counts.__setitem__(name, self._counts[name] + 1))

    def exchange(self, controller_context):
        """Handle the bus; copy each newly received message into its subscriber on either side."""
        self.driver.lcm.HandleSubscriptions(0)
        fresh = {name for name, count in self._counts.items() if count != self._absorbed.get(name)}
        if not fresh:
            return
        self._absorbed.update({name: self._counts[name] for name in fresh})
        for name, subscriber in self.station.subscribers.items():
            if name in fresh:
                subscriber.ExecuteForcedEvents(subscriber.GetMyMutableContextFromRoot(controller_context))
        for name, subscriber in self.driver.subscribers.items():
            if name in fresh:
                subscriber.ExecuteForcedEvents(subscriber.GetMyMutableContextFromRoot(self.driver.context))

    def advance(self, simulator, t_final: float, monitor=None):
        """Advance both sides to ``t_final``; ``monitor(context)`` after each tick, stopping early when it
        returns ``EventStatus.ReachedTermination``."""
        context = simulator.get_context()
        self.exchange(simulator.get_mutable_context())
        while context.get_time() < t_final:
            k = np.floor(context.get_time() / self.period + 1e-9) + 1.0
            target = min(k * self.period, t_final)
            simulator.AdvanceTo(target)                 # the controller's updates at the last tick
            self.station.publish_commands(context)      # ... and the commands they produced, now
            self.exchange(simulator.get_mutable_context())
            if self.driver_running:
                self.driver.advance_to(target)          # the robot's updates at that tick, with those commands
                self.driver.publish_status()            # ... and the state they produced, now
            self.exchange(simulator.get_mutable_context())
            if monitor is not None and reached_termination(monitor(context)):
                return

    def wrap(self, simulator) -> "LockstepSimulator":
        return LockstepSimulator(simulator, self)


def reached_termination(status) -> bool:
    return status is not None and status.severity() == EventStatus.Severity.kReachedTermination


class LockstepSimulator:
    """The controller's Simulator, whose ``AdvanceTo`` also steps the simulated robot; it takes over the
    Simulator's monitor and calls it after each tick of both sides (everything else is the wrapped
    Simulator's)."""

    def __init__(self, simulator, lockstep: Lockstep):
        self._simulator = simulator
        self.lockstep = lockstep
        self._monitor = simulator.get_monitor()
        simulator.clear_monitor()

    def set_monitor(self, monitor):
        self._monitor = monitor

    def get_monitor(self):
        return self._monitor

    def clear_monitor(self):
        self._monitor = None

    def AdvanceTo(self, t: float):
        self.lockstep.advance(self._simulator, t, self._monitor)

    def __getattr__(self, name):
        return getattr(self._simulator, name)

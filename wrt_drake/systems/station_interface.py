"""What a controller needs of a station: the :class:`Station` protocol.

Two stations implement it: the simulated one (:class:`wrt_drake.systems.station.SimulatedStation`, a
MultibodyPlant in the same diagram) and the hardware one (:class:`wrt_drake.hardware.interface.HardwareStation`,
the same ports backed by LCM). The executor, estimator, decision procedure, episode runner and visualisers are
wired to ``diagram``'s ports (the contract tabled in :mod:`wrt_drake.systems.station`) and ask the rest here,
so they never need to know which station they run on.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Station(Protocol):
    """A built station: its diagram, what it was built for, and the handles a runner needs.

    Poses are 4x4 homogeneous matrices in the world frame W: ``X_WO`` the object O, ``X_WH`` the palm H.
    """

    #: The station's diagram; ports ``arm.position``, ``hand.position`` in and ``arm.state_measured``,
    #: ``hand.state_measured``, ``tactile`` out (see :mod:`wrt_drake.systems.station`).
    diagram: object
    scenario: object                 # the Scenario it was built for
    object_spec: object              # the ObjectSpec of the object on the table
    kinematics: object               # the ArmKinematics of its robot (with the start configuration q_start)

    def initialize(self, station_context) -> None:
        """Prepare ``station_context`` (the station's own context) before the simulator initialises: drivers at
        rest at the start configuration (simulation), or the first status awaited (hardware)."""

    def X_WO(self, root_context) -> np.ndarray:
        """The object's true pose at ``root_context``'s time; all NaN when it is unknown (a real robot)."""

    def X_WH(self, root_context) -> np.ndarray:
        """The palm's true pose at ``root_context``'s time; all NaN when it is unknown (a real robot)."""

    @property
    def X_WO_nominal(self) -> np.ndarray:
        """The scenario's nominal object pose (the centre of the initial belief)."""

    def goal_wrt(self):
        """The object's goal WRT ``tau*``."""

    @property
    def has_scene_graph(self) -> bool:
        """Whether ``diagram`` exports SceneGraph's ``query_object`` (what MeshcatVisualizer draws); a station
        without one is drawn from its measured joints instead."""

    def wrap_simulator(self, simulator):
        """The simulator a runner advances, given Drake's Simulator of the whole diagram: that Simulator itself,
        or one whose ``AdvanceTo`` also steps a simulated robot behind a bus (the in-process loopback). Its
        ``set_monitor`` monitor sees the state after every step of everything it advances."""

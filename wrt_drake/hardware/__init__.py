"""Hardware station mode: the station's port contract carried over LCM.

* :mod:`~wrt_drake.hardware.channels` - every channel, its Drake message type, direction and fields, and the
  encoders/decoders both sides use (the README's table is generated from the same list);
* :mod:`~wrt_drake.hardware.interface` - ``build_hardware_station(scenario)``: a diagram with the simulated
  station's ports, backed by ``LcmInterfaceSystem``/``LcmSubscriberSystem``/``LcmPublisherSystem``;
* :mod:`~wrt_drake.hardware.safety` - the command filter between the controller and the publishers
  (joint limits, velocity limit, non-finite commands, stale or silent status streams);
* :mod:`~wrt_drake.hardware.sim_driver` - the simulated robot on the far side of the same channels;
* :mod:`~wrt_drake.hardware.lockstep` - the controller and an in-process simulated robot advanced tick by tick;
* :mod:`~wrt_drake.hardware.loopback` - both in one process on a ``memq://`` bus (``Loopback(url).station``).
"""

"""Contact material shared by the hand, the objects and the table (SI units).

Point contact needs an explicit stiffness: without one Drake estimates it from the penetration allowance
and the light objects sank centimetres into the table. With ``k = 2e5 N/m`` on both sides (effective
``1e5 N/m`` in series), a 2 kg cooler sinks 0.2 mm and a 40 N squeeze 0.4 mm.
"""

POINT_CONTACT_STIFFNESS_N_PER_M = 2.0e5
HUNT_CROSSLEY_DISSIPATION_S_PER_M = 10.0

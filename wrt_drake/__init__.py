"""wrt-drake: task-driven tactile exploration for a Barrett WAM + BarrettHand on Drake."""

from wrt_drake.determinism import pin_numerics as _pin_numerics

_pin_numerics()

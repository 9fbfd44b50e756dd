"""The BarrettHand's joint order as the station presents it (``hand.state_measured``) and the command layout.

``hand.state_measured`` is ``[q; v]`` with the eight joints in :data:`JOINT_NAMES` order.
``hand.position`` (the command) is ``[spread, f1_inner, f2_inner, f3_inner]``: like the real hand's
controller, the station mirrors the spread onto F1 and F2 and couples each fingertip as ``tip = inner / 3``
(capped at the fingertip limit).
"""

JOINT_NAMES = ("f1_spread", "f2_spread", "f1_inner", "f1_tip", "f2_inner", "f2_tip", "f3_inner", "f3_tip")
NUM_JOINTS = len(JOINT_NAMES)
SPREAD_INDICES = (0, 1)
INNER_INDICES = (2, 4, 6)
TIP_INDICES = (3, 5, 7)
INNER_MAX = 2.44
TIP_MAX = 0.84
TIP_RATIO = 1.0 / 3.0
SPREAD_MAX = 3.14159
COMMAND_SIZE = 4


def expand_command(command):
    """``[spread, f1, f2, f3]`` -> eight joint targets in :data:`JOINT_NAMES` order."""
    spread, f1, f2, f3 = command
    targets = [spread, spread]
    for inner in (f1, f2, f3):
        targets += [inner, min(max(inner * TIP_RATIO, 0.0), TIP_MAX)]
    return targets

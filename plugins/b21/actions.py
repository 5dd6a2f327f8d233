"""The robot's discrete motor commands (paper: "move forward, turn left, or turn right").

``act_learner(None)`` is the world's 'no command': the robot stands still for that step
(:data:`STOP` where a command is kept as a number). :func:`toward` and :func:`away` are compiled:
the rules and the wall follower call them from their compiled step functions too.
"""

from mirrorsim.compiled import njit

FORWARD = 0
LEFT = 1
RIGHT = 2
#: no command (None) where a command is a number: the world's step state, the trace
STOP = -1
ACTIONS = (FORWARD, LEFT, RIGHT)
NAMES = {FORWARD: "forward", LEFT: "left", RIGHT: "right", None: "stop"}


@njit()
def toward(side):  # pragma: no cover - compiled
    """The turn that brings the heading toward a wall on ``side`` (+1 left, -1 right)."""
    return LEFT if side > 0 else RIGHT


@njit()
def away(side):  # pragma: no cover - compiled
    """The turn that takes the heading away from a wall on ``side``."""
    return RIGHT if side > 0 else LEFT

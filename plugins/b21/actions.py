"""The robot's discrete motor commands (paper: "move forward, turn left, or turn right").

``act_learner(None)`` is the world's 'no command': the robot stands still for that step.
"""

FORWARD = 0
LEFT = 1
RIGHT = 2
ACTIONS = (FORWARD, LEFT, RIGHT)
NAMES = {FORWARD: "forward", LEFT: "left", RIGHT: "right", None: "stop"}


def toward(side: int) -> int:
    """The turn that brings the heading toward a wall on ``side`` (+1 left, -1 right)."""
    return LEFT if side > 0 else RIGHT


def away(side: int) -> int:
    """The turn that takes the heading away from a wall on ``side``."""
    return RIGHT if side > 0 else LEFT

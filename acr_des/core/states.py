"""The robot's states (the paper's FSM, Fig. 2A, plus the physical sub-states of a contact)."""

from __future__ import annotations

from enum import IntEnum


class State(IntEnum):
    """A robot's state: the paper's FSM states plus the physical sub-states turning and pushing."""

    AT_HOME = 0
    RESTING = 1
    GOING_TO_DIG = 2
    DIGGING = 3
    GOING_HOME = 4
    FAULTY = 5
    TURNING = 6  # turning around (at the face, on a reversal): holds both lanes over its turning room
    PUSHING = 7  # an Active Contact Response under way

    @property
    def label(self) -> str:
        """The state's name in lower case, as the tables write it (``going_home``)."""
        return LABELS[self]


LABELS = {s: s.name.lower() for s in State}

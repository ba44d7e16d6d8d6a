"""Every error rascal-nav raises, in one stable place.

The classes are defined by the Rust extension (one per Rust error variant) and
re-exported here; catch ``RascalError`` for all of them.

    RascalError
    +-- InvalidConfig          a parameter out of range (the message names the key)
    +-- InvalidCostmap         unusable costmap shape, resolution or origin
    +-- BadFile                an input file that cannot be read (names file and line)
    +-- BadMessage             a message or filter input that is NaN, infinite or out of order
    +-- MappingInputError      scans, poses or tilts that cannot be assembled
    +-- MissionTransitionError an event the mission's current state cannot take
    +-- ControlError           controller inputs it cannot use (empty path, NaN pose)
    +-- EstimationError        Gated (failed a chi-square gate), SingularInnovation
    +-- PlanningError
        +-- OutOfBounds        StartOutOfBounds, GoalOutOfBounds
        +-- Occupied           StartOccupied, GoalOccupied
        +-- NoPath
"""

from rascal_nav._core import (
    BadMessage,
    ControlError,
    EstimationError,
    Gated,
    GoalOccupied,
    GoalOutOfBounds,
    InvalidConfig,
    InvalidCostmap,
    MappingInputError,
    MissionTransitionError,
    NoPath,
    Occupied,
    OutOfBounds,
    PlanningError,
    RascalError,
    SingularInnovation,
    StartOccupied,
    StartOutOfBounds,
)


class BadFile(RascalError):
    """An input file is missing, unreadable or malformed; the message names the file
    and, where it applies, the line."""


__all__ = [
    "BadFile",
    "BadMessage",
    "ControlError",
    "EstimationError",
    "Gated",
    "GoalOccupied",
    "GoalOutOfBounds",
    "InvalidConfig",
    "InvalidCostmap",
    "MappingInputError",
    "MissionTransitionError",
    "NoPath",
    "Occupied",
    "OutOfBounds",
    "PlanningError",
    "RascalError",
    "SingularInnovation",
    "StartOccupied",
    "StartOutOfBounds",
]

"""The model and the messages: the rig parameter model, errors and validation, and the data
the cores exchange (plant state and samples, excitation segments, plant and PLL events).
Topic layouts (:mod:`vines_msgs_py.topics`) import ROS only when a message is built."""

from vines_msgs_py.errors import VinesError
from vines_msgs_py.events import (
    ExcitationEvent,
    ImpactEvent,
    PlantEvent,
    PLLEvent,
    PLLStatus,
    SeparationEvent,
    SettledPoint,
    StickEvent,
)
from vines_msgs_py.excitation import ExcitationError, ExcitationSegment
from vines_msgs_py.params import (
    FIG9_NORMALIZED_STATE,
    TABLE1,
    ParameterError,
    ParameterWarning,
    RigParameters,
)
from vines_msgs_py.state import PlantState, Samples

__all__ = [
    "FIG9_NORMALIZED_STATE",
    "TABLE1",
    "ExcitationError",
    "ExcitationEvent",
    "ExcitationSegment",
    "ImpactEvent",
    "PLLEvent",
    "PLLStatus",
    "ParameterError",
    "ParameterWarning",
    "PlantEvent",
    "PlantState",
    "RigParameters",
    "Samples",
    "SeparationEvent",
    "SettledPoint",
    "StickEvent",
    "VinesError",
]

"""The model and the messages: the rig parameter model, errors and validation, and the data
the cores exchange (plant state and samples, excitation segments, plant and PLL events).
Topic layouts (:mod:`vines_msgs_py.topics`) import ROS only when a message is built.
Names are imported on first use: importing the package imports none of its modules
but :mod:`vines_msgs_py.lazy`."""

from typing import TYPE_CHECKING

from vines_msgs_py.lazy import lazy_exports

if TYPE_CHECKING:  # for type checkers; at run time a name is imported when first used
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

_EXPORTS = {
    "VinesError": "vines_msgs_py.errors",
    "ExcitationEvent": "vines_msgs_py.events",
    "ImpactEvent": "vines_msgs_py.events",
    "PlantEvent": "vines_msgs_py.events",
    "PLLEvent": "vines_msgs_py.events",
    "PLLStatus": "vines_msgs_py.events",
    "SeparationEvent": "vines_msgs_py.events",
    "SettledPoint": "vines_msgs_py.events",
    "StickEvent": "vines_msgs_py.events",
    "ExcitationError": "vines_msgs_py.excitation",
    "ExcitationSegment": "vines_msgs_py.excitation",
    "FIG9_NORMALIZED_STATE": "vines_msgs_py.params",
    "TABLE1": "vines_msgs_py.params",
    "ParameterError": "vines_msgs_py.params",
    "ParameterWarning": "vines_msgs_py.params",
    "RigParameters": "vines_msgs_py.params",
    "PlantState": "vines_msgs_py.state",
    "Samples": "vines_msgs_py.state",
}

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

__getattr__ = lazy_exports(_EXPORTS)

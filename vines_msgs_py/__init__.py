"""Shared vines definitions: the rig parameter model, topics, QoS and message layouts."""

from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import TABLE1, ParameterError, ParameterWarning, RigParameters

__all__ = ["TABLE1", "ParameterError", "ParameterWarning", "RigParameters", "VinesError"]

"""Decay analysis: the backbone from a free decay with Eqs. (93)-(95), its estimators, regime
labels and report with residuals against the closed form (66). No ROS and no bag I/O (those
live in :mod:`vines_ros`); plots in :mod:`vines_decay_analyzer.backbone_plots` (matplotlib).
Names are imported on first use: importing the package imports none of its modules."""

from typing import TYPE_CHECKING

from vines_msgs_py.lazy import lazy_exports

if TYPE_CHECKING:  # for type checkers; at run time a name is imported when first used
    from vines_decay_analyzer.estimators import FREQUENCY_METHODS, EstimatorError
    from vines_decay_analyzer.extraction import DecayData, DecayDataError, Impacts, extract_backbone
    from vines_decay_analyzer.report import BackbonePoint, BackboneReport

_EXPORTS = {
    "FREQUENCY_METHODS": "vines_decay_analyzer.estimators",
    "EstimatorError": "vines_decay_analyzer.estimators",
    "DecayData": "vines_decay_analyzer.extraction",
    "DecayDataError": "vines_decay_analyzer.extraction",
    "Impacts": "vines_decay_analyzer.extraction",
    "extract_backbone": "vines_decay_analyzer.extraction",
    "BackbonePoint": "vines_decay_analyzer.report",
    "BackboneReport": "vines_decay_analyzer.report",
}

__all__ = [
    "FREQUENCY_METHODS",
    "BackbonePoint",
    "BackboneReport",
    "DecayData",
    "DecayDataError",
    "EstimatorError",
    "Impacts",
    "extract_backbone",
]

__getattr__ = lazy_exports(_EXPORTS)

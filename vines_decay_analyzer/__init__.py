"""Decay analysis: the backbone from a free decay with Eqs. (93)-(95), its estimators, regime
labels and report with residuals against the closed form (66). No ROS and no bag I/O (those
live in :mod:`vines_ros`); plots in :mod:`vines_decay_analyzer.backbone_plots` (matplotlib)."""

from vines_decay_analyzer.estimators import FREQUENCY_METHODS, EstimatorError
from vines_decay_analyzer.extraction import DecayData, DecayDataError, Impacts, extract_backbone
from vines_decay_analyzer.report import BackbonePoint, BackboneReport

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

"""The PLL core for phase-resonance testing (Sec. 5.1, Fig. 6): phase detector, low-pass
filter, PI controller, VCO, and lock/settle/release supervision. No ROS: the PLL node lives
in :mod:`vines_ros.pll_node`."""

from vines_pll_node.config import PLLConfig, PLLConfigError, parse_pll_section, preset
from vines_pll_node.pll import PhaseLockedLoop, PLLError

__all__ = [
    "PLLConfig",
    "PLLConfigError",
    "PLLError",
    "PhaseLockedLoop",
    "parse_pll_section",
    "preset",
]

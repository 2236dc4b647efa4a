"""The PLL core for phase-resonance testing (Sec. 5.1, Fig. 6): phase detector, low-pass
filter, PI controller, VCO, and lock/settle/release supervision. No ROS: the PLL node lives
in :mod:`vines_ros.pll_node`.
Names are imported on first use: importing the package imports none of its modules."""

from typing import TYPE_CHECKING

from vines_msgs_py.lazy import lazy_exports

if TYPE_CHECKING:  # for type checkers; at run time a name is imported when first used
    from vines_pll_node.config import PLLConfig, PLLConfigError, parse_pll_section, preset
    from vines_pll_node.pll import PhaseLockedLoop, PLLError

_EXPORTS = {
    "PLLConfig": "vines_pll_node.config",
    "PLLConfigError": "vines_pll_node.config",
    "parse_pll_section": "vines_pll_node.config",
    "preset": "vines_pll_node.config",
    "PhaseLockedLoop": "vines_pll_node.pll",
    "PLLError": "vines_pll_node.pll",
}

__all__ = [
    "PLLConfig",
    "PLLConfigError",
    "PLLError",
    "PhaseLockedLoop",
    "parse_pll_section",
    "preset",
]

__getattr__ = lazy_exports(_EXPORTS)

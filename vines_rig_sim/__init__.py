"""The plant core: the LO-VI NES impact oscillator (Eqs. 1-2) as an exact event-driven
integrator (closed-form flow between events, certified impact detection, Zeno cascades and
sticking). No ROS: the plant node lives in :mod:`vines_ros.plant_node`.
Names are imported on first use: importing the package imports none of its modules."""

from typing import TYPE_CHECKING

from vines_msgs_py.lazy import lazy_exports

if TYPE_CHECKING:  # for type checkers; at run time a name is imported when first used
    from vines_rig_sim.errors import EventCapError, PlantError
    from vines_rig_sim.plant import CONTACT_TOLERANCE, ImpactPlant

_EXPORTS = {
    "EventCapError": "vines_rig_sim.errors",
    "PlantError": "vines_rig_sim.errors",
    "CONTACT_TOLERANCE": "vines_rig_sim.plant",
    "ImpactPlant": "vines_rig_sim.plant",
}

__all__ = ["CONTACT_TOLERANCE", "EventCapError", "ImpactPlant", "PlantError"]

__getattr__ = lazy_exports(_EXPORTS)

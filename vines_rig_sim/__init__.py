"""The plant core: the LO-VI NES impact oscillator (Eqs. 1-2) as an exact event-driven
integrator (closed-form flow between events, certified impact detection, Zeno cascades and
sticking). No ROS: the plant node lives in :mod:`vines_ros.plant_node`."""

from vines_rig_sim.errors import EventCapError, PlantError
from vines_rig_sim.plant import CONTACT_TOLERANCE, ImpactPlant

__all__ = ["CONTACT_TOLERANCE", "EventCapError", "ImpactPlant", "PlantError"]

"""Plant: the LO-VI NES impact oscillator (Eqs. 1-2) as an exact event-driven core + ROS node."""

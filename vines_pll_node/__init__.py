"""Phase-locked loop for phase-resonance testing (Sec. 5.1): pure core and ROS node."""

"""The experiment layer: scenes (the one configuration schema), the one closed-loop step,
the end-of-scene rule, the headless runner and the stepped backbone. Uses the cores; no ROS."""

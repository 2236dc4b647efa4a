"""The ROS 2 layer: environment and spinning, topics over rclpy, the node shells over the
experiment's drivers (plant, PLL, analyzer), the recorder, bag I/O and salvage, and the
launcher behind ``vines run``. Modules import rclpy themselves; importing this package does
not."""

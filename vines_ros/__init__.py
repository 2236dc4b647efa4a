"""The ROS 2 layer: environment and spinning, the node shells over the experiment's drivers
(plant, PLL, analyzer), the recorder, bag I/O and salvage, and the launcher behind
``vines run``. Names are imported on first use: importing this package imports no rclpy."""

from vines_msgs_py.lazy import lazy_exports

_EXPORTS = {
    "PlantNode": "vines_ros.plant_node",
    "PLLNode": "vines_ros.pll_node",
    "AnalyzerNode": "vines_ros.analyzer_node",
    "VinesNode": "vines_ros.node_base",
    "RunPlan": "vines_ros.launcher",
    "run_in_process": "vines_ros.launcher",
    "run_processes": "vines_ros.launcher",
    "read_run": "vines_ros.bag",
    "open_bag": "vines_ros.bag",
    "salvage_bag": "vines_ros.salvage",
    "ros_environment": "vines_ros.environment",
    "reserve_domain_id": "vines_ros.domain",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(_EXPORTS)

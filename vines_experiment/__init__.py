"""The experiment layer: scenes (the one configuration schema), the one closed-loop step,
the end-of-scene rule, the headless runner and the stepped backbone. Uses the cores; no ROS.

Names are imported on first use: ``from vines_experiment import load_scene`` loads only what
the scene needs."""

from vines_msgs_py.lazy import lazy_exports

_EXPORTS = {
    "DEFAULT_SCENE": "vines_experiment.scene",
    "Scene": "vines_experiment.scene",
    "SceneError": "vines_experiment.scene",
    "load_scene": "vines_experiment.scene",
    "parse_scene": "vines_experiment.scene",
    "shipped_scenes": "vines_experiment.scene",
    "EndSettings": "vines_experiment.end_rule",
    "EndOfScene": "vines_experiment.end_rule",
    "PlantDriver": "vines_experiment.plant_driver",
    "PLLController": "vines_experiment.closed_loop",
    "closed_loop_step": "vines_experiment.closed_loop",
    "pll_scene": "vines_experiment.closed_loop",
    "run_scene_loop": "vines_experiment.closed_loop",
    "run_scene": "vines_experiment.headless",
    "stepped_backbone": "vines_experiment.backbone_steps",
    "impact_regime": "vines_experiment.regime",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(_EXPORTS)

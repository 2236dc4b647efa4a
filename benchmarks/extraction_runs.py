"""Decays for the extraction benchmarks, produced by the plant core and the PLL core.

- :func:`free_decay`: the Fig. 9 initial conditions in free decay (ImpactPlant alone);
- :func:`default_experiment`: Fig. 9 initial conditions, PLL at G = 1.1 until it settles,
  release at a zero crossing of e, free decay (vines_experiment.closed_loop.run_scene_loop).
"""

from __future__ import annotations

import numpy as np

from vines_decay_analyzer.extraction import DecayData, Impacts
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1, RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.plant import ImpactPlant

FIG9 = FIG9_NORMALIZED_STATE
SAMPLE_RATE = 1000.0


def _impacts(events) -> Impacts:
    hits = [e for e in events if e.type == "impact"]
    return Impacts(
        t=[e.t for e in hits],
        wall=[e.wall for e in hits],
        rel_vel_before=[e.rel_vel_before for e in hits],
        rel_vel_after=[e.rel_vel_after for e in hits],
    )


def free_decay(duration: float, rig: RigParameters = TABLE1) -> DecayData:
    """Free decay from the Fig. 9 initial conditions, sampled at 1 kHz for ``duration`` s."""
    plant = ImpactPlant.from_normalized(rig, *FIG9)
    t = np.arange(1, int(duration * SAMPLE_RATE) + 1) / SAMPLE_RATE
    s = plant.advance_to(t[-1], t)
    return DecayData(rig, s.t, s.q1, s.q1_dot, s.q2, s.q2_dot, s.e, _impacts(plant.pop_events()))


def default_experiment(G: float = 1.1, rig: RigParameters = TABLE1) -> tuple[DecayData, float]:
    """PLL lock at G, release, free decay; returns the data and the PLL's release time."""
    from vines_experiment.closed_loop import pll_scene, run_scene_loop
    from vines_pll_node.config import PLLConfig

    state = PlantState(*rig.from_normalized_state(*FIG9))
    scene = pll_scene(rig, state, PLLConfig(), G, duration=120.0, sample_rate=SAMPLE_RATE)
    result = run_scene_loop(scene)
    s = result.samples
    data = DecayData(
        rig, s.t, s.q1, s.q1_dot, s.q2, s.q2_dot, s.e, _impacts(result.plant_events), G=G
    )
    return data, result.pll.release_time


def stepped_reference(rig: RigParameters = TABLE1) -> list[tuple[float, float]]:
    """(C̃, σ_c) of the settled stepped-G PLL points (vines_experiment.backbone_steps)."""
    from vines_experiment.backbone_steps import stepped_backbone

    return [(p.C2, p.sigma_c) for p in stepped_backbone(rig) if p.status == "settled"]

"""write_plots draws the paper's views (Figs. 9, 10, 12, 15, 16) as PNG files."""

from __future__ import annotations

import numpy as np

import vines_theory as theory
from vines_decay_analyzer.backbone_plots import PLOT_FILES, write_plots
from vines_decay_analyzer.extraction import DecayData, Impacts, extract_backbone
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1
from vines_rig_sim.plant import ImpactPlant

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_write_plots_produces_every_figure_as_png(tmp_path):
    plant = ImpactPlant.from_normalized(TABLE1, *FIG9_NORMALIZED_STATE)
    t = np.arange(1, 6001) / 1000.0
    s = plant.advance_to(t[-1], t)
    hits = [e for e in plant.pop_events() if e.type == "impact"]
    impacts = Impacts(
        t=[e.t for e in hits],
        wall=[e.wall for e in hits],
        rel_vel_before=[e.rel_vel_before for e in hits],
        rel_vel_after=[e.rel_vel_after for e in hits],
    )
    data = DecayData(TABLE1, s.t, s.q1, s.q1_dot, s.q2, s.q2_dot, s.e, impacts)
    C2_ref = np.array([0.1, 0.2, 0.4])
    reference = list(zip(C2_ref, theory.backbone_sigma(C2_ref, TABLE1.R) + 0.01, strict=True))
    report = extract_backbone(data, reference_points=reference)
    paths = write_plots(report, data, tmp_path / "plots")
    assert sorted(p.name for p in paths) == sorted(PLOT_FILES.values())
    for path in paths:
        content = path.read_bytes()
        assert content.startswith(PNG_SIGNATURE)
        width, height = int.from_bytes(content[16:20], "big"), int.from_bytes(content[20:24], "big")
        assert width >= 800 and height >= 500

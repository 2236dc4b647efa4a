"""``vines theory`` and ``vines design`` run in-process and agree with the library."""

import json
import math

import pytest

import vines_theory as th
from vines_cli.main import main
from vines_msgs_py.params import TABLE1
from vines_theory.design import design_nes

THEORY_KEYS = {
    "epsilon",
    "lambda",
    "omega0",
    "R",
    "B_min",
    "C2_min",
    "C2_max",
    "k1",
    "k2",
    "k3",
    "k4",
    "k5",
    "k6",
    "alpha",
    "K",
    "xi",
    "xi_min",
    "D_LO",
    "D_NES",
    "D_LO_NES",
}
DESIGN_KEYS = {
    "R_opt",
    "r_opt",
    "b_min",
    "b_max",
    "epsilon",
    "m",
    "D_NES",
    "C2_min",
    "C2_max",
    "warnings",
}


def _run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_theory_json_agrees_with_library(capsys):
    out = _run_json(capsys, ["theory", "--G", "1.1", "--sigma", "-1.5", "--json"])
    assert out.keys() >= THEORY_KEYS | {"resonance", "G_min", "equilibria"}
    rig = TABLE1
    R, lam = rig.R, rig.lam
    assert out["epsilon"] == rig.epsilon and out["lambda"] == lam and out["R"] == R
    assert out["C2_min"] == th.C2_min(R) and out["C2_max"] == th.C2_max(R)
    assert out["k4"] == th.k_coefficients(R, lam, -1.5)["k4"]
    assert out["K"] == th.K_tilde(R) and out["xi"] == th.xi(R)
    assert out["D_LO_NES"] == th.D_LO_NES(rig.epsilon, lam, R)
    assert out["G_min"] == th.G_min(R, lam, -1.5)
    for branch in ("right", "left"):
        state = out["resonance"][branch]
        assert state.keys() >= {"C2", "B", "sigma", "Omega"}
        assert state["C2"] == th.resonance_amplitude(1.1, R, lam, branch)
        assert state["Omega"] == th.backbone_Omega(state["C2"], R, rig.epsilon, branch)
    assert out["equilibria"] == th.equilibria(R, lam, 1.1, -1.5)
    assert all(e.keys() >= {"B", "C2", "gamma", "stable"} for e in out["equilibria"])


def test_theory_without_solution_gives_null(capsys):
    out = _run_json(capsys, ["theory", "--G", "0.01", "--json"])
    assert out["resonance"] == {"right": None, "left": None}
    assert "equilibria" not in out


def test_theory_text_and_plots(capsys, tmp_path):
    assert main(["theory", "--G", "1.1", "--sigma", "-1.5", "--plot", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "C̃_min" in text and "(66)" in text and "G_min" in text
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "backbone.png",
        "equilibria_map.png",
        "sim.png",
        "xi.png",
    ]


def test_theory_reads_params_file_and_flags(capsys, tmp_path):
    params = tmp_path / "rig.yaml"
    params.write_text("vines_plant:\n  ros__parameters:\n    rig:\n      r: 0.5\n")
    out = _run_json(capsys, ["theory", "--scene", str(params), "--set", "rig.b=0.01", "--json"])
    assert out["R"] == pytest.approx(th.R_from_r(0.5))
    assert out["rig"]["b"] == 0.01


def test_design_json_agrees_with_library(capsys):
    argv = ["design", "--q1-max", "0.03", "--q1-min", "0.006", "--damping", "0.01", "--json"]
    out = _run_json(capsys, argv)
    assert out.keys() >= DESIGN_KEYS
    expected = design_nes(0.03, 0.006, 0.01, (TABLE1.M, TABLE1.c, TABLE1.k)).as_dict()
    assert out == expected
    assert out["b_min"] == out["b_max"] and out["warnings"]  # degenerate interval reported


def test_plastic_rig_warns_on_stderr(capsys):
    assert main(["theory", "--set", "rig.r=0", "--json"]) == 0
    captured = capsys.readouterr()
    assert "plastic" in captured.err
    assert json.loads(captured.out)["warnings"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["theory", "--G", "-1"], "--G must lie in (0, 1e+06]"),
        (["theory", "--G", "1e300"], "--G must lie in (0, 1e+06]"),
        (["theory", "--sigma", "1e300", "--json"], "--sigma must lie in [-1e+06, 1e+06]"),
        (["theory", "--set", "rig.r=1.5"], "r must lie in [0, 1]"),
        (["theory", "--set", "rig.M=0"], "M must lie in [1e-06, 1e+07] kg"),
        (["theory", "--set", "rig.k=1e100"], "k must lie in [0.001, 1e+12] N/m"),
        (["theory", "--plot", ""], "--plot: the path is empty"),
        (["theory", "--plot", "/proc/x"], "--plot /proc/x: cannot create directory"),
        (["design", "--q1-max", "1e300", "--q1-min", "0.006", "--damping", "0.01"], "q1_max"),
        (["design", "--q1-max", "0.03", "--q1-min", "0.006", "--damping", "1.5"], "below 1"),
        (["design", "--q1-max", "0.006", "--q1-min", "0.03", "--damping", "0.01"], "q1_min"),
        (["design", "--q1-max", "0.03", "--q1-min", "0.006", "--damping", "0.001"], "D_LO"),
    ],
)
def test_bad_input_exits_2_without_traceback(capsys, argv, message):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert message in captured.err and "Traceback" not in captured.err
    assert len(captured.err.splitlines()) == 1 and captured.out == ""


def test_unparsable_flag_is_one_argparse_line(capsys):
    assert main(["theory", "--G", "lots"]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [
        "vines theory: error: argument --G: invalid float value: 'lots' (see vines theory --help)"
    ]


def test_extreme_rig_in_range_gives_finite_json(capsys):
    """At the corners of the rig ranges and at the largest G and |sigma| every number printed
    is finite or null (JSON has no inf or NaN)."""
    argv = ["theory", "--scene", "free_decay_fig9", "--G", "1e6", "--sigma=-1e6", "--json"]
    corner = ["rig.M=1e-6", "rig.m=1e-6", "rig.k=1e-3", "rig.c=1e10", "rig.b=1e-9", "rig.r=1"]
    out = _run_json(capsys, argv + [a for s in corner for a in ("--set", s)])
    assert out["lambda"] == pytest.approx(1e10 / (1e-6 * math.sqrt(1e-3 / 1e-6)))
    assert out["R"] == 0.0 and out["xi"] is None


def test_resonance_is_an_equilibrium_of_54_at_its_own_detuning(capsys):
    """The quartic of (64) and the quadratic (54) are independent routes to the same state:
    at σ = σ_R each resonant state is a root of (54), with γ = -π/2 and the same stability."""
    out = _run_json(capsys, ["theory", "--G", "1.1", "--json"])
    R, lam = TABLE1.R, TABLE1.lam
    for branch in ("right", "left"):
        state = out["resonance"][branch]
        matches = [
            e
            for e in th.equilibria(R, lam, 1.1, state["sigma"])
            if e["C2"] == pytest.approx(state["C2"], rel=1e-9)
        ]
        assert len(matches) == 1 and matches[0]["branch"] == branch
        assert matches[0]["gamma"] == pytest.approx(-math.pi / 2, abs=1e-9)
        assert matches[0]["stable"] == state["stable"]
    # docs/theory.md: both stable along the SIM, only the right one inside (56)
    assert out["resonance"]["right"]["in_stable_range"]
    assert not out["resonance"]["left"]["in_stable_range"]

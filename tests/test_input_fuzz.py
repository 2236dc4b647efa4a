"""Every bad input is one line and exit code 2 (issue 12 item 6).

Property tests feed malformed scene documents, YAML texts and params files (random nesting,
wrong types, huge, NaN and infinite numbers, unknown keys, YAML tags, binary and non-UTF-8
bytes, deep nesting, long strings) to the YAML reader, to ``load_scene`` and through the
``vines`` entry point in-process: every outcome is a valid Scene, or a VinesError whose
message is one line; never another exception. A parametrized test then replays each
reproducer of the issue by name.

Examples are derandomized (the same on every run) and few enough that the module takes
well under 30 s.
"""

from __future__ import annotations

import copy
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from vines_cli.main import main
from vines_experiment.scene import Scene, load_scene, parse_scene
from vines_experiment.yaml_input import MAX_DEPTH, parse_yaml
from vines_msgs_py.errors import VinesError

FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

# --- strategies ------------------------------------------------------------------------------
SCENE_WORDS = [
    "description", "rig", "initial", "excitation", "pll", "end", "t0", "duration", "output",
    "M", "c", "k", "m", "b", "r", "q1", "q1_dot", "q2", "q2_dot", "normalized", "v", "w",
    "v_prime", "w_prime", "mode", "G", "Omega", "phase", "free", "fixed", "K_p", "K_I",
    "control_rate", "initial_phase", "lock_periods", "sample_rate", "decay_duration",
    "inactive_periods", "ros__parameters", "scene", "/**", "vines_plant", "preset", "table2",
]  # fmt: skip
"""Keys and words a scene or params file holds: random documents hit the schema often."""

NUMBER_TEXTS = [
    "0", "-0", "1", "1.1", "1e-12", "1e-170", "1e100", "1e300", "1e400", "-1e400", ".inf",
    "-.inf", ".nan", "010", "0x1f", "0o17", "1_000", "1:30", "0.0000001",
    "4.9e-324", "1.7976931348623157e308", "-5", "3.0",
]  # fmt: skip
"""Plain scalars around the edges of YAML 1.2 numbers and float64."""

TAGGED_TEXTS = [
    "!!binary aGk=", "!!float abc", "!!int x", "!!bool yes", "!!timestamp 2001-13-45",
    "!!python/object:os.system ls", "!!set {a, b}", "!custom x", "!!str 1", "!!null ''",
    "!!omap [{a: 1}]", "!!float 1e5", "&anchor 1", "*anchor",
]  # fmt: skip
"""Explicit tags, anchors and aliases."""

words = st.sampled_from(SCENE_WORDS)
plain_text = st.text(
    alphabet=st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=20
).map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"')
scalar_texts = st.one_of(
    st.sampled_from(NUMBER_TEXTS),
    st.sampled_from(TAGGED_TEXTS),
    words,
    plain_text,
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(["true", "false", "yes", "null", "~", "''"]),
    st.sampled_from([400, 5000]).map(lambda n: "9" * n),  # a long integer, a long number
    st.sampled_from([100, 5000]).map(lambda n: "'" + "x" * n + "'"),  # long strings
)


def _flow_mapping(items: list[tuple[str, str]]) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in items) + "}"


yaml_texts = st.recursive(
    scalar_texts,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]"),
        st.lists(st.tuples(st.one_of(words, scalar_texts), inner), max_size=4).map(_flow_mapping),
    ),
    max_leaves=12,
)
"""Flow-style YAML documents of random nesting, keys and scalars (valid YAML or not)."""

deep_texts = st.integers(MAX_DEPTH - 2, 3000).flatmap(
    lambda n: st.sampled_from(["[" * n + "]" * n, "{a: " * n + "1" + "}" * n, "[" * n])
)
mutated_texts = st.tuples(yaml_texts, st.text(max_size=5), st.integers(0, 200)).map(
    lambda t: t[0][: t[2]] + t[1] + t[0][t[2] :]
)
any_text = st.one_of(yaml_texts, deep_texts, mutated_texts)

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**400), 10**400),
    st.sampled_from([0.0, 1e-300, 1e300, -1.0, 1.1, 1e-9, 1e6, 1e5, 4.9e-324]),
)
leaf_values: st.SearchStrategy[Any] = st.one_of(
    numbers, st.booleans(), st.none(), st.text(max_size=8), words, st.binary(max_size=4)
)
values = st.recursive(
    leaf_values,
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(words, inner, max_size=4)),
    max_leaves=8,
)
PLAUSIBLE = {
    "rig": {"M": 3.807, "c": 2.53, "k": 11680.0, "m": 0.032, "b": 0.015, "r": 0.65},
    "initial": {"q1": 0.001, "q1_dot": 0.0, "q2": 0.0, "q2_dot": 0.1, "normalized": {"v": 1.0}},
    "excitation": {"mode": "fixed", "G": 1.1, "Omega": 0.99, "phase": 0.5},
    "pll": {"K_p": 0.2, "K_I": 0.004, "control_rate": 200.0, "initial_phase": 1.0,
            "lock_periods": 10, "preset": "table2", "Omega_VCO": 0.99},
    "end": {"decay_duration": 10.0, "inactive_amplitude": 0.1, "inactive_periods": 5},
    "output": {"sample_rate": 100.0},
}  # fmt: skip
"""Sections and keys with a valid value each: documents mix these with bad values."""
SECTION_KEYS = {section: list(keys) for section, keys in PLAUSIBLE.items()}


def setting_value(section: str, key: str) -> st.SearchStrategy[Any]:
    """The valid value, a number of its order of magnitude times 1e-3..1e3, or any value."""
    valid = PLAUSIBLE[section][key]
    scaled = st.floats(1e-3, 1e3).map(lambda f: f * valid) if type(valid) is float else values
    return st.one_of(st.just(valid), scaled, values)


TEMPLATES = [
    {"rig": PLAUSIBLE["rig"], "initial": {"q1": 0.001}, "duration": 1.0},
    {"excitation": {"mode": "fixed", "G": 1.1, "Omega": 0.99, "phase": 0.5}, "duration": 2.0,
     "output": {"sample_rate": 100.0}},
    {"excitation": {"mode": "pll", "G": 1.1}, "pll": {"K_p": 0.2, "control_rate": 200.0},
     "end": PLAUSIBLE["end"], "duration": 5.0, "t0": 1.0},
]  # fmt: skip
"""Valid scene documents (free, fixed, pll) that :func:`scene_documents` edits."""


@st.composite
def scene_documents(draw: st.DrawFn) -> dict:
    """A valid scene document with 0 to 4 edits: a key set to a value of its own magnitude,
    a wrong type, an extreme number or a nested structure; an unknown key; a whole section
    replaced."""
    document = copy.deepcopy(draw(st.sampled_from(TEMPLATES)))
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 2, 4]))):  # edits; none a third of the time
        section = draw(st.sampled_from([*SECTION_KEYS, "duration", "t0", "description"]))
        if section not in SECTION_KEYS:
            document[section] = draw(st.one_of(numbers, values))
            continue
        key = draw(st.sampled_from([*SECTION_KEYS[section], "unknown", None]))
        if key is None:
            document[section] = draw(values)
        elif isinstance(document.get(section), dict):
            value = values if key == "unknown" else setting_value(section, key)
            document[section][key] = draw(value)
        else:
            document[section] = {key: draw(values)}
    return document


def dumped(document: Any, as_params: bool) -> bytes:
    if as_params:
        document = {"vines_plant": {"ros__parameters": document}}
    return yaml.safe_dump(document, default_flow_style=False).encode()


file_contents = st.one_of(
    st.tuples(scene_documents(), st.booleans()).map(lambda t: dumped(*t)),
    any_text.map(str.encode),
    st.binary(max_size=200),
)
"""A scene or params file: a near-schema document, random YAML text, or random bytes."""
assignments = st.lists(
    st.tuples(
        st.sampled_from([f"{s}.{k}" for s, ks in SECTION_KEYS.items() for k in ks] + ["rig"]),
        any_text,
    ),
    max_size=2,
)


# --- helpers ---------------------------------------------------------------------------------
def one_line(message: str) -> bool:
    return len(message.splitlines()) == 1 and message.strip() == message and bool(message)


def assert_scene_or_one_line_error(load) -> str:
    """Call ``load()``; it returns a Scene or raises a VinesError of one line."""
    try:
        scene = load()
    except VinesError as exc:
        assert one_line(str(exc)), repr(str(exc))
        event(f"error: {type(exc).__name__}")
        return "error"
    assert isinstance(scene, Scene)
    event("scene")
    return "scene"


def run_cli(capsys, argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_exit_2_one_line(capsys, argv: list[str]) -> str:
    code, _, err = run_cli(capsys, argv)
    assert code == 2, (argv[:4], err[-500:])
    assert len(err.splitlines()) == 1, err[-2000:]
    assert "Traceback" not in err
    return err


# --- property tests ---------------------------------------------------------------------------
@FUZZ
@given(any_text)
def test_the_yaml_reader_returns_a_value_or_one_line_error(text):
    try:
        parse_yaml(text, "fuzz")
    except VinesError as exc:
        assert one_line(str(exc)), repr(str(exc))
        event("error")
    else:
        event("value")


@FUZZ
@given(st.floats(allow_nan=False, allow_infinity=False), st.integers(-(10**20), 10**20))
def test_yaml_numbers_are_yaml_1_2(x, n):
    """A float's repr reads back as that float (``1e-12`` included), an integer as an int."""
    document = parse_yaml(f"x: {x!r}\nn: {n}", "numbers")
    assert document == {"x": x, "n": n} and type(document["n"]) is int


@FUZZ
@given(scene_documents())
def test_parse_scene_gives_a_scene_or_one_line_error(document):
    assert_scene_or_one_line_error(lambda: parse_scene(document))


@FUZZ
@given(file_contents, st.booleans())
def test_scene_and_params_files_give_a_scene_or_one_line_error(tmp_path, data, as_params):
    """Any file content, also indented under a params file's ros__parameters."""
    path = tmp_path / "fuzz.yaml"
    if as_params:
        indented = b"".join(b"    " + line for line in data.splitlines(keepends=True))
        data = b"vines_plant:\n  ros__parameters:\n" + indented
    path.write_bytes(data)
    assert_scene_or_one_line_error(lambda: load_scene(path))


@FUZZ
@given(file_contents, assignments)
def test_the_cli_reads_any_file_and_set_into_one_line_or_a_result(
    tmp_path, capsys, data, assignments
):
    """``vines theory --scene FILE --set KEY=VALUE --json`` in-process: exit 0 with a JSON
    object, or exit 2 with one line on stderr."""
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(data)
    argv = ["theory", "--scene", str(path), "--json"]
    for key, text in assignments:
        argv += ["--set", f"{key}={text}"]
    code, out, err = run_cli(capsys, argv)
    event(f"exit {code}")
    assert code in (0, 2), err[-2000:]
    if code == 2:
        assert len(err.splitlines()) == 1 and out == "", err[-2000:]
    else:
        assert "NaN" not in out and "Infinity" not in out


keyed_values = st.sampled_from([(s, k) for s, ks in SECTION_KEYS.items() for k in ks]).flatmap(
    lambda sk: st.tuples(st.just(f"{sk[0]}.{sk[1]}"), setting_value(*sk))
)


@FUZZ
@given(keyed_values)
def test_simulate_set_of_any_value_is_checked_before_the_run(capsys, monkeypatch, keyed):
    """``vines simulate --set key=<YAML of any value>``: a scene the run would get, or one
    line and exit 2 (the run itself is replaced: this is about input, not simulation)."""
    import vines_experiment.headless as headless

    ran: list[Scene] = []

    def no_run(scene, out_dir, progress=None, **_):
        ran.append(scene)
        return {"wall_time_s": 0.0, "counts": {}}

    monkeypatch.setattr(headless, "run_scene", no_run)
    key, value = keyed
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()
    code, _, err = run_cli(capsys, ["simulate", "--out", os.devnull, "--set", f"{key}={text}"])
    event(f"exit {code}")
    assert code in (0, 2), err[-2000:]
    assert code == 0 or len(err.splitlines()) == 1, err[-2000:]
    assert (code == 0) == bool(ran)


# --- the reproducers, by name ------------------------------------------------------------
def _file(content: bytes | str, name: str = "input.yaml"):
    def make(tmp: Path) -> str:
        path = tmp / name
        if isinstance(content, str):
            path.write_text(content)
        else:
            path.write_bytes(content)
        return str(path)

    return make


def _fifo(tmp: Path) -> str:
    os.mkfifo(tmp / "fifo.yaml")
    return str(tmp / "fifo.yaml")


def _samples_csv_is_a_directory(tmp: Path) -> str:
    (tmp / "D" / "samples.csv").mkdir(parents=True)
    return str(tmp / "D")


ALIAS_BOMB = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)
DEEP = "[" * 3000 + "]" * 3000

REPRODUCERS: dict[str, tuple[list[str | Any], str]] = {
    "nesting 3000 deep in a file": (["simulate", _file(f"duration: {DEEP}\n")], "nesting"),
    "nesting 3000 deep in --set": (["simulate", "--set", f"duration={DEEP}"], "nesting"),
    "binary params file": (["simulate", _file(bytes(range(256)) * 4)], "not UTF-8"),
    "non-UTF-8 params file": (["simulate", _file("description: caf\xe9\n".encode("latin-1"))],
                              "not UTF-8"),
    "directory as params file": (["simulate", lambda tmp: str(tmp)], "not a regular file"),
    "ros__parameters: [1, 2]": (["simulate", _file("vines_plant:\n  ros__parameters: [1, 2]\n")],
                                "ros__parameters must be a mapping"),
    "--set pll={1: 2, foo: 3}": (["simulate", "--set", "pll={1: 2, foo: 3}"], "unknown pll key"),
    "rig.k=1e100": (["simulate", "free_decay_fig9", "--set", "rig.k=1e100"],
                    "k must lie in [0.001, 1e+12] N/m"),
    "excitation.G=1e300": (["simulate", "fixed_G1.1", "--set", "excitation.G=1e300"],
                           "excitation.G must lie in [0, 1e+06]"),
    "theory --G 1e300": (["theory", "--G", "1e300"], "--G must lie in (0, 1e+06]"),
    "theory --sigma 1e300 --json": (["theory", "--sigma", "1e300", "--json"],
                                    "--sigma must lie in [-1e+06, 1e+06]"),
    "--plot /proc/x": (["theory", "--plot", "/proc/x"], "cannot create directory /proc/x"),
    "backbone-steps --plot /proc/x": (["backbone-steps", "--G", "1.1", "--plot", "/proc/x"],
                                      "cannot create directory /proc/x"),
    "backbone-steps --G 1e300": (["backbone-steps", "--G", "1e300"], "--G values must lie in"),
    "--out D with D/samples.csv a directory": (
        ["simulate", "free_decay_fig9", "--set", "duration=0.1", "--force", "--out",
         _samples_csv_is_a_directory], "samples.csv"),
    "rig.b=1e-170": (["simulate", "free_decay_fig9", "--set", "rig.b=1e-170"],
                     "b must lie in [1e-09, 1000] m"),
    "cavity below the plant's resolution": (
        ["simulate", "free_decay_fig9", "--set", "initial={q1: 1.0, q2: 1.0}", "--set",
         "rig.b=1e-9"], "b >= 7.11e-09 m"),
    "alias bomb under pll.K_p in a file": (
        ["simulate", _file("excitation: {mode: pll, G: 1.1}\npll:\n  K_p:\n"
                           + "".join(f"    {line}\n" for line in ALIAS_BOMB.splitlines()))],
        "aliases are not accepted"),
    "alias bomb under pll.K_p in --set": (
        ["simulate", "--set", "pll.K_p={" + ", ".join(ALIAS_BOMB.splitlines()) + "}"],
        "aliases are not accepted"),
    "--params /dev/zero": (["simulate", "/dev/zero"], "not a regular file"),
    "--params FIFO": (["simulate", _fifo], "not a regular file"),
    "pll.control_rate: 1e6": (["simulate", "--set", "pll.control_rate=1e6"],
                              "pll.control_rate must lie in (0, 100000] Hz"),
    "output.sample_rate: 1e9": (["simulate", "--set", "output.sample_rate=1e9"],
                                "output.sample_rate must lie in [0, 1e+06] Hz"),
    "t0=1e300": (["simulate", "--set", "t0=1e300"], "too coarse for the duration"),
    "duration=1e10 s on Table 1": (["simulate", "free_decay_fig9", "--set", "duration=1e10"],
                                   "too coarse for the linear period"),
    "integer beyond float64": (["simulate", "--set", "duration=1" + "0" * 400],
                               "duration must be finite"),
    "pll.initial_phase=1e300": (["simulate", "--set", "pll.initial_phase=1e300"],
                                "pll.initial_phase must lie in [-6.28319, 6.28319]"),
    "pll.lock_periods=10**400": (["simulate", "--set", "pll.lock_periods=1" + "0" * 400],
                                 "pll.lock_periods must be an integer in [1, 1000000]"),
    "initial.normalized.v=1e300": (["simulate", "--set", "initial.normalized.v=1e300"],
                                   "below what the plant resolves"),
    "empty scene path": (["simulate", ""], "empty"),
    "empty --plot": (["theory", "--plot", ""], "--plot: the path is empty"),
    "scene name too long": (["simulate", "x" * 5000], "File name too long"),
    "design --q1-max 1e300": (["design", "--q1-max", "1e300", "--q1-min", "0.006", "--damping",
                               "0.01", "--json"], "q1_max must lie in [1e-09, 1000] m"),
    "unparsable float": (["theory", "--G", "lots"], "invalid float value"),
    "key with a newline": (["simulate", "--set", 'rig={"a\\nb": 1}'], "unknown rig"),
}  # fmt: skip


@pytest.mark.parametrize("name", list(REPRODUCERS))
def test_each_reproducer_is_one_line_and_exit_2(tmp_path, capsys, name):
    template, fragment = REPRODUCERS[name]
    argv = [part(tmp_path) if callable(part) else part for part in template]
    if argv[0] == "simulate" and "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    err = assert_exit_2_one_line(capsys, argv)
    assert err.startswith(f"vines {argv[0]}: error: "), err
    assert fragment in err, err
    assert not (tmp_path / "out").exists()  # refused before any output


def test_the_installed_command_prints_one_line_too(tmp_path):
    """The console entry point (not only main() in-process): one line, exit 2."""
    path = tmp_path / "deep.yaml"
    path.write_text(f"duration: {DEEP}\n")
    result = subprocess.run(
        [sys.executable, "-m", "vines_cli", "simulate", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        f"vines simulate: error: scene {path}: nesting deeper than {MAX_DEPTH} levels"
    ]


def test_a_scene_at_the_range_limits_is_accepted():
    """The limits are inclusive and a scene on them loads: no false refusals at the edges."""
    scene = load_scene(
        "free_decay_fig9", ["rig.b=1e-9", "rig.k=1e12", "rig.M=1e-6", "duration=1e-6"]
    )
    assert scene.rig.b == 1e-9 and scene.rig.omega0 == pytest.approx(1e9)
    pll = load_scene(
        "paper_experiment", ["pll.control_rate=1e5", "output.sample_rate=1e6", "duration=1.0"]
    )
    assert pll.pll is not None and pll.pll.control_rate == 1e5 and pll.sample_rate == 1e6
    # float64 times near 1e8 s are 1.5e-8 s apart: 1e6 of them, 0.015 s, is below the period
    assert load_scene("free_decay_fig9", ["duration=1e8", "output.sample_rate=0"]).duration == 1e8


def test_the_cavity_limit_scales_with_the_motion():
    """b must be 1e6 x the contact tolerance (32 float64 epsilons) x the motion's scale A,
    about 7.1e-9 A (here A = |q1| = |q2|)."""
    for scale in (1.0, 1e3):
        limit = 1e6 * 32 * sys.float_info.epsilon * scale
        initial = f"initial={{q1: {scale}, q2: {scale}}}"
        with pytest.raises(VinesError, match=re.escape(f"b >= {limit:.3g} m")):
            load_scene("free_decay_fig9", [initial, f"rig.b={6e-9 * scale}"])
        assert load_scene("free_decay_fig9", [initial, f"rig.b={8e-9 * scale}"]).rig.b > 0


def test_json_never_prints_inf_or_nan(capsys):
    """R = 0 (r = 1): xi is infinite; JSON says null."""
    code, out, _ = run_cli(capsys, ["theory", "--set", "rig.r=1", "--json"])
    assert code == 0 and '"xi": null' in out
    assert not any(word in out for word in ("Infinity", "NaN"))
    assert math.isfinite(float(out.split('"D_NES": ')[1].split(",")[0]))

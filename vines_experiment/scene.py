"""Scene files: one YAML document describes one experiment (docs/architecture.md).

```yaml
description: one line shown by `vines simulate --list`
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}   # Table 1 for missing keys
initial: {q1: 0.0, q1_dot: 0.0, q2: 0.0, q2_dot: 0.0}                # SI, missing keys 0
#   or   {normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}}
excitation: {mode: free}     # | {mode: fixed, G: 1.1, Omega: 0.9901, phase: 0.0}
                             # | {mode: pll, G: 1.1}
pll: {...}                   # mode pll only: validated by vines_pll_node.config.parse_pll_section
t0: 0.0                      # s, start time (optional)
duration: 5.0                # s
output: {sample_rate: 1000.0}  # Hz; 0 or absent: no samples
```
Unknown keys are errors naming the key; ``--set dotted.key=value`` overrides any key (the value
is read as YAML, so numbers, booleans and strings work).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from vines_msgs_py.checks import finite_number
from vines_msgs_py.errors import VinesError
from vines_msgs_py.excitation import ExcitationSegment
from vines_msgs_py.params import TABLE1, RigParameters
from vines_msgs_py.state import PlantState
from vines_rig_sim.plant import CONTACT_TOLERANCE

SCENE_KEYS = ("description", "rig", "initial", "excitation", "pll", "t0", "duration", "output")
SI_STATE_KEYS = ("q1", "q1_dot", "q2", "q2_dot")
NORMALIZED_STATE_KEYS = ("v", "w", "v_prime", "w_prime")
EXCITATION_KEYS = {
    "free": ("mode",),
    "fixed": ("mode", "G", "Omega", "phase"),
    "pll": ("mode", "G"),
}
OUTPUT_KEYS = ("sample_rate",)


class SceneError(VinesError, ValueError):
    """A scene file or override is invalid (the message names the key)."""


@dataclass(frozen=True)
class ExcitationSpec:
    """The scene's ``excitation:`` section: mode "free", "fixed" (G, Omega, phase) or "pll" (G)."""

    mode: str
    G: float = 0.0
    Omega: float = 1.0
    phase: float = 0.0


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    ``pll`` is the object returned by ``vines_pll_node.config.parse_pll_section`` for mode pll
    (None otherwise) and ``pll_mapping`` the raw ``pll:`` mapping it came from; ``source`` is the
    file the scene was read from; ``mapping`` the document after overrides.
    """

    rig: RigParameters
    initial_state: PlantState
    excitation: ExcitationSpec
    pll: Any
    pll_mapping: dict | None
    t0: float
    duration: float
    sample_rate: float
    description: str
    source: str
    mapping: dict

    @property
    def name(self) -> str:
        return Path(self.source).stem

    def excitation_segments(self) -> list[ExcitationSegment]:
        """The open-loop segments from t0 (none for free decay and for PLL mode)."""
        spec = self.excitation
        if spec.mode != "fixed":
            return []
        amplitude = self.rig.E_from_G(spec.G)
        omega = self.rig.omega_from_Omega(spec.Omega)
        return [ExcitationSegment(self.t0, amplitude, spec.phase, omega)]

    def as_mapping(self) -> dict:
        """The scene document with every override applied (a deep copy)."""
        return copy.deepcopy(self.mapping)


# --- locating scenes ---
def _shipped_dir():
    return resources.files("vines_experiment") / "scenes"


def shipped_scenes() -> dict[str, str]:
    """Names of the scenes shipped with the package -> their one-line description."""
    import yaml

    scenes = {}
    for entry in sorted(_shipped_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".yaml"):
            try:
                document = yaml.safe_load(entry.read_text()) or {}
            except yaml.YAMLError:
                document = {}
            description = document.get("description", "") if isinstance(document, dict) else ""
            scenes[entry.name[: -len(".yaml")]] = str(description)
    return scenes


def resolve_scene(name_or_path: str | Path) -> Path:
    """A scene file path, or the shipped scene of that name (with or without .yaml)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    name = path.name[: -len(".yaml")] if path.name.endswith(".yaml") else path.name
    candidate = _shipped_dir() / f"{name}.yaml"
    if str(path) == path.name and candidate.is_file():
        return Path(str(candidate))
    shipped = ", ".join(shipped_scenes()) or "none"
    raise SceneError(
        f"no scene file {str(name_or_path)!r} and no shipped scene of that name "
        f"(shipped: {shipped})"
    )


# --- reading and overriding ---
def apply_override(document: dict, assignment: str) -> None:
    """Apply one ``dotted.key=value`` override in place (value parsed as YAML)."""
    import yaml

    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SceneError(f"--set expects KEY=VALUE, got {assignment!r}")
    try:
        value = yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError as exc:
        raise SceneError(f"--set {key}: value {text!r} is not valid YAML: {exc}") from None
    parts = key.split(".")
    node = document
    for depth, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            where = ".".join(parts[: depth + 1])
            raise SceneError(f"--set {key}: {where} is not a mapping")
        node = child
    node[parts[-1]] = value


def load_scene(name_or_path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Scene:
    """Read, override and validate a scene file or shipped scene."""
    import yaml

    path = resolve_scene(name_or_path)
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise SceneError(f"scene {path} is not valid YAML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene {path}: {exc}") from None
    if document is None:
        document = {}
    if not isinstance(document, dict):
        raise SceneError(f"scene {path} must be a mapping of {', '.join(SCENE_KEYS)}")
    for assignment in overrides:
        apply_override(document, assignment)
    return parse_scene(document, source=str(path))


def parse_scene(document: dict, source: str = "<scene>") -> Scene:
    """Validate a scene document (already overridden)."""
    _check_keys(document, SCENE_KEYS, "scene")
    rig = _parse_rig(document.get("rig"))
    excitation = _parse_excitation(document.get("excitation"))
    pll_mapping = document.get("pll")
    if excitation.mode == "pll":
        pll_mapping = _mapping(pll_mapping, "pll") if pll_mapping is not None else {}
        from vines_pll_node.config import parse_pll_section

        pll = parse_pll_section(pll_mapping, rig)
    elif pll_mapping is not None:
        raise SceneError(f"pll: only allowed with excitation.mode pll, not {excitation.mode!r}")
    else:
        pll = None
    duration = _number(document.get("duration"), "duration", minimum=0.0, strict=True)
    t0 = _number(document.get("t0", 0.0), "t0")
    output = _mapping(document.get("output") or {}, "output")
    _check_keys(output, OUTPUT_KEYS, "output")
    sample_rate = _number(output.get("sample_rate", 0.0) or 0.0, "output.sample_rate", 0.0)
    description = document.get("description", "")
    if not isinstance(description, str):
        raise SceneError("description must be a string")
    return Scene(
        rig=rig,
        initial_state=_parse_initial(document.get("initial"), rig),
        excitation=excitation,
        pll=pll,
        pll_mapping=copy.deepcopy(pll_mapping),
        t0=t0,
        duration=duration,
        sample_rate=sample_rate,
        description=description,
        source=source,
        mapping=copy.deepcopy(document),
    )


# --- validation helpers ---
def _mapping(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where} must be a mapping, got {value!r}")
    return value


def _check_keys(mapping: dict, allowed, where: str) -> None:
    unknown = sorted(str(k) for k in mapping if k not in allowed)
    if unknown:
        raise SceneError(
            f"unknown key(s) {', '.join(unknown)} in {where}; allowed: {', '.join(allowed)}"
        )


def _number(value: Any, where: str, minimum: float | None = None, strict: bool = False) -> float:
    if value is None:
        raise SceneError(f"{where} is required")
    value = finite_number(where, value, SceneError)
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        relation = ">" if strict else ">="
        raise SceneError(f"{where} must be {relation} {minimum}, got {value}")
    return value


def _parse_rig(section: Any) -> RigParameters:
    if section is None:
        return TABLE1
    section = _mapping(section, "rig")
    _check_keys(section, tuple(TABLE1.as_dict()), "rig")
    values = {k: _number(v, f"rig.{k}") for k, v in section.items()}
    return RigParameters.from_mapping({**TABLE1.as_dict(), **values})


def _parse_excitation(section: Any) -> ExcitationSpec:
    if section is None:
        return ExcitationSpec("free")
    section = _mapping(section, "excitation")
    mode = section.get("mode")
    if not isinstance(mode, str) or mode not in EXCITATION_KEYS:
        raise SceneError(
            f"excitation.mode must be one of {', '.join(EXCITATION_KEYS)}, got {mode!r}"
        )
    _check_keys(section, EXCITATION_KEYS[mode], f"excitation (mode {mode})")
    if mode == "free":
        return ExcitationSpec("free")
    # the PLL's level must be > 0 (it sets the loop's amplitude); fixed forcing may be zero
    G = _number(section.get("G"), "excitation.G", minimum=0.0, strict=mode == "pll")
    if mode == "pll":
        return ExcitationSpec("pll", G=G)
    Omega = _number(section.get("Omega"), "excitation.Omega", minimum=0.0, strict=True)
    phase = _number(section.get("phase", 0.0), "excitation.phase")
    return ExcitationSpec("fixed", G=G, Omega=Omega, phase=phase)


def _parse_initial(section: Any, rig: RigParameters) -> PlantState:
    if section is None:
        return PlantState(0.0, 0.0, 0.0, 0.0)
    section = _mapping(section, "initial")
    if "normalized" in section:
        if len(section) > 1:
            raise SceneError("initial: give either q1, q1_dot, q2, q2_dot or normalized, not both")
        normalized = _mapping(section["normalized"], "initial.normalized")
        _check_keys(normalized, NORMALIZED_STATE_KEYS, "initial.normalized")
        values = [
            _number(normalized.get(k, 0.0), f"initial.normalized.{k}")
            for k in NORMALIZED_STATE_KEYS
        ]
        state = PlantState(*rig.from_normalized_state(*values))
        where = "initial.normalized.w"
    else:
        _check_keys(section, (*SI_STATE_KEYS, "normalized"), "initial")
        state = PlantState(*(_number(section.get(k, 0.0), f"initial.{k}") for k in SI_STATE_KEYS))
        where = "initial: q1 - q2"
    if abs(state.relative_displacement) > rig.b * (1.0 + CONTACT_TOLERANCE):
        raise SceneError(
            f"{where}: the particle must start inside the cavity, |q1 - q2| <= b = {rig.b} m, "
            f"got |q1 - q2| = {abs(state.relative_displacement)!r} m"
        )
    return state

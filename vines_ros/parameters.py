"""ROS parameters from the one schema: a node's settings and its scene, declared and
validated once (vines_msgs_py.settings, vines_experiment.scene).

Every parameter a node is given (``-p name:=value``, ``--params-file``, ``vines run``) is
checked against the schema: an unknown name is an error, an integer where a double is
declared is accepted, values are validated by the settings classes. Then every setting of
the schema is declared with its doc (``ros2 param describe``), holding the validated value.
"""

from __future__ import annotations

from typing import Any

from vines_experiment.scene import DEFAULT_SCENE, Scene, load_scene, parse_scene, schema
from vines_msgs_py.errors import VinesError
from vines_msgs_py.settings import SchemaEntry, from_mapping, nest, schema_entries
from vines_ros.node_settings import NodeSettingsError

SCENE_PARAMETER = SchemaEntry(
    "scene",
    str,
    DEFAULT_SCENE,
    "Scene (shipped name or file) the scene parameters start from; "
    "empty: the parameters are the whole scene.",
)
ROS_OWN = ("use_sim_time", "start_type_description_service")
ROS_OWN_PREFIXES = ("qos_overrides.",)


def node_schema(settings_class: type, with_scene: bool) -> list[SchemaEntry]:
    """Every parameter a node declares: its settings, then (with a scene) the scene's."""
    entries = schema_entries(settings_class)
    if with_scene:
        entries += [SCENE_PARAMETER, *schema()]
    return entries


def check_names(given: dict[str, Any], entries: list[SchemaEntry], node_name: str) -> None:
    """Unknown parameter names are an error that names them."""
    known = {e.key for e in entries}
    unknown = sorted(
        name
        for name in given
        if name not in known and name not in ROS_OWN and not name.startswith(ROS_OWN_PREFIXES)
    )
    if unknown:
        raise NodeSettingsError(
            f"unknown parameter(s) {', '.join(unknown)} for {node_name} "
            f"(`{node_name.replace('_', '-')} --help` lists them)"
        )


def settings_from(given: dict[str, Any], settings_class: type) -> Any:
    """The node's settings (the keys of ``settings_class``) from the given parameters."""
    keys = {e.key for e in schema_entries(settings_class)}
    values = {k: v for k, v in given.items() if k in keys}
    if "wait_for" in values and isinstance(values["wait_for"], list):
        values["wait_for"] = tuple(values["wait_for"])
    return from_mapping(settings_class, values, "parameters", NodeSettingsError)


def scene_from(given: dict[str, Any]) -> Scene:
    """The scene: the ``scene`` parameter's document, the scene parameters applied on top."""
    scene_keys = {e.key for e in schema()}
    values = {k: v for k, v in given.items() if k in scene_keys}
    base = given.get("scene", DEFAULT_SCENE)
    if not isinstance(base, str):
        raise NodeSettingsError(f"scene must be a string, got {base!r}")
    if base:
        return load_scene(base, values=values)
    try:
        document = nest(values)
    except VinesError as exc:
        raise NodeSettingsError(str(exc)) from None
    return parse_scene(document, source="<parameters>")


def describe(entry: SchemaEntry) -> str:
    unit = f" [{entry.unit}]" if entry.unit else ""
    return f"{entry.doc}{unit}"


def help_text(node_name: str, summary: str, entries: list[SchemaEntry]) -> str:
    """The ``--help`` text of a node: usage and every parameter with type, default and doc."""
    lines = [
        f"usage: {node_name.replace('_', '-')} [--ros-args -p NAME:=VALUE ... --params-file FILE]",
        "",
        summary,
        "",
        "parameters (a params file takes the same names, nested or dotted):",
    ]
    width = max(len(e.key) for e in entries)
    for e in entries:
        default = "" if e.default is None else f" (default {e.default!r})"
        lines.append(f"  {e.key:<{width}}  {e.type_name:<13} {describe(e)}{default}")
    return "\n".join(lines)

"""Write vines_ros/bag/msgdefs.py from rosbags' Jazzy type store:
``.venv/bin/python scripts/write_msgdefs.py``."""

import subprocess
import sys
from pathlib import Path

from vines_msgs_py import topics
from vines_ros.bag.layout import jazzy_typestore

HEAD = '''"""The message definitions and type hashes of the vines topics' types, as rosbags' Jazzy
type store gives them (``generate_msgdef``, ``hash_rihs01``): the bag writer registers its
schemas from this table instead of building the whole type store (about 0.2 s at the start
of every recording). tests/test_bag_io.py checks the table against rosbags; after a rosbags
upgrade changes them, regenerate it with ``python scripts/write_msgdefs.py``."""

from __future__ import annotations

DEFINITIONS: dict[str, tuple[str, str]] = {
'''


def literal(text: str, indent: str) -> str:
    parts = text.splitlines(keepends=True)
    return "(\n" + "".join(f"{indent}    {p!r}\n" for p in parts) + f"{indent})"


def main() -> None:
    store = jazzy_typestore()
    names = sorted({t.type_name for t in topics.ALL_TOPICS} | {topics.BACKBONE.type_name})
    out = [HEAD]
    for name in names:
        msgdef = store.generate_msgdef(name, ros_version=2)[0]
        out.append(f"    {name!r}: (\n        {literal(msgdef, '        ')},\n")
        out.append(f"        {store.hash_rihs01(name)!r},\n    ),\n")
    out.append("}\n" + '"""Type name -> (ros2msg text with its dependencies, RIHS01 hash)."""\n')
    path = Path(__file__).resolve().parents[1] / "vines_ros" / "bag" / "msgdefs.py"
    path.write_text("".join(out))
    subprocess.run([sys.executable, "-m", "ruff", "format", str(path)], check=True)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

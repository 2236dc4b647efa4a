"""Fast DDS shared-memory files left in /dev/shm by dead processes, and their removal."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SHM = Path("/dev/shm")


def clean_dead_shared_memory() -> None:
    """Remove the Fast DDS shared-memory files of dead processes (~0.2 s).

    ``fastdds shm clean`` removes segments whose ``_el`` lock is free. A port segment can also
    outlive every process with no ``_el`` file at all (its last user was SIGKILLed after the
    owner exited); such a file, mapped by no live process, is removed too with its mutex.
    Live participants' files are never touched."""

    fastdds = Path(sys.executable).with_name("fastdds")
    subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, check=False, timeout=30)
    for name in orphan_shm_ports():
        (SHM / name).unlink(missing_ok=True)
        (SHM / f"sem.{name}_mutex").unlink(missing_ok=True)


def orphan_shm_ports() -> set[str]:
    """Fast DDS port segments with no ``_el`` lock that no live process has mapped."""
    ports = [p.name for p in SHM.glob("fastrtps_port*") if not p.name.endswith("_el")]
    mapped = _mapped_shm_names()  # after the listing: a port made meanwhile is not listed
    return {name for name in ports if name not in mapped and not (SHM / f"{name}_el").exists()}


def _mapped_shm_names() -> set[str]:
    """Names of the /dev/shm files that some live process has mapped or open."""
    names: set[str] = set()
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            maps = (proc / "maps").read_text()
        except OSError:
            continue  # exited meanwhile, or not ours to read
        names.update(
            line.rsplit("/dev/shm/", 1)[1].split()[0]
            for line in maps.splitlines()
            if "/dev/shm/" in line
        )
        try:
            names.update(
                Path(os.readlink(fd)).name
                for fd in (proc / "fd").iterdir()
                if os.readlink(fd).startswith("/dev/shm/")
            )
        except OSError:
            continue
    return names

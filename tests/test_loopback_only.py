"""Nothing of a `vines run` leaves loopback: every UDP/TCP socket of its processes is bound to
127.0.0.1 (or ::1), none connects elsewhere, and no Fast DDS file appears in /dev/shm.

The run is started with a hostile DDS environment (the variables, and a profile in the working
directory, that widen discovery when vines does not override them), so the test checks that
vines applies its own in every mode.

The sockets are read from /proc while the run lives (``/proc/<pid>/fd`` inodes against
``/proc/<pid>/net/{udp,udp6,tcp,tcp6}``); docs/interfaces.md, "Network exposure", has the
same measurement by hand. A bound address is checked rather than the interface's packet
counter: other traffic on a CI machine makes a counter noisy, and a socket bound to 127.0.0.1
cannot send from another interface.
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import subprocess
import time
from pathlib import Path

import pytest
from conftest import kill_session, vines_command

pytestmark = pytest.mark.ros

HOSTILE = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",  # multicast on every interface
    "ROS_LOCALHOST_ONLY": "1",  # rcl forces LOCALHOST: rmw_fastrtps binds to 0.0.0.0
    "FASTRTPS_DEFAULT_PROFILES_FILE": "/nonexistent/profile.xml",
}
WORKING_DIRECTORY_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="defaults" is_default_profile="true"><rtps/></participant>
</profiles>
"""
"""Fast DDS loads DEFAULT_FASTRTPS_PROFILES.xml from the working directory after the
configured profile: this one would put the run back on Fast DDS's defaults (multicast)."""
INET_TABLES = ("udp", "udp6", "tcp", "tcp6")
FASTDDS_SHM = ("fastrtps_", "sem.fastrtps_", "fast_datasharing")
"""Fast DDS's /dev/shm files (transport ports, segments, data sharing). Not counted:
lttng-ust-wait-*, which the tracing library of the ROS wheels maps in every process."""


def _address(text: str) -> tuple[ipaddress.IPv4Address | ipaddress.IPv6Address, int]:
    """An address of /proc/net/{udp,tcp}[6]: hex, 32-bit words in (little-endian) host order."""
    host, port = text.split(":")
    raw = bytes.fromhex(host)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    address = ipaddress.ip_address(words)
    return address, int(port, 16)


def _is_loopback(address) -> bool:
    mapped = getattr(address, "ipv4_mapped", None)
    return address.is_loopback or (mapped is not None and mapped.is_loopback)


def off_loopback(table: str, local: str, remote: str) -> str | None:
    """The socket in words if it is bound, or connected, to anything but loopback."""
    (local_ip, local_port), (remote_ip, remote_port) = _address(local), _address(remote)
    unconnected = remote_ip.is_unspecified and remote_port == 0
    if _is_loopback(local_ip) and (unconnected or _is_loopback(remote_ip)):
        return None
    return f"{table} {local_ip}:{local_port} -> {remote_ip}:{remote_port}"


def _session_processes(session_id: int) -> list[int]:
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # exited meanwhile
        if int(fields[3]) == session_id and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


def _inet_table(pid: int) -> dict[str, tuple[str, str, str]]:
    """inode -> (table, local, remote) of every inet socket of the process's network
    namespace."""
    table = {}
    for name in INET_TABLES:
        try:
            rows = Path(f"/proc/{pid}/net/{name}").read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            table[fields[9]] = (name, fields[1], fields[2])
    return table


def _open_files(pid: int) -> tuple[set[str], set[str]]:
    """The process's socket inodes, and the Fast DDS /dev/shm files it holds open or mapped."""
    sockets, shm = set(), set()
    try:
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            with contextlib.suppress(OSError):  # closed meanwhile
                target = os.readlink(fd)
                if target.startswith("socket:["):
                    sockets.add(target[len("socket:[") : -1])
                elif target.startswith("/dev/shm/"):
                    shm.add(target)
        maps = Path(f"/proc/{pid}/maps").read_text()
        shm.update(line.split()[-1] for line in maps.splitlines() if " /dev/shm/" in line)
    except OSError:
        pass  # exited meanwhile: keep what was read
    return sockets, {path for path in shm if Path(path).name.startswith(FASTDDS_SHM)}


def watch_run(args: list[str], env: dict[str, str], cwd: Path, timeout: float = 90.0):
    """Run ``vines ARGS`` in ``cwd`` in its own session; poll every process of the session until it
    ends. Returns (exit code, stderr, {pid: {(table, local, remote)}}, {/dev/shm paths})."""
    proc = subprocess.Popen(
        vines_command(*args),
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    sockets: dict[int, set[tuple[str, str, str]]] = {}
    shm: set[str] = set()
    deadline = time.monotonic() + timeout
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            for pid in _session_processes(proc.pid):
                inodes, files = _open_files(pid)
                table = _inet_table(pid)
                sockets.setdefault(pid, set()).update(table[i] for i in inodes if i in table)
                shm |= files
            time.sleep(0.02)
        _, err = proc.communicate(timeout=10)
    finally:
        kill_session(proc.pid)  # nothing, unless it hung
        proc.wait(timeout=10)
    return proc.returncode, err, sockets, shm


@pytest.mark.parametrize(
    ("mode", "processes"), [("in-process", 1), ("--processes", 3)], ids=["in_process", "processes"]
)
def test_run_binds_to_loopback_only_and_uses_no_shared_memory(mode, processes, tmp_path):
    (tmp_path / "DEFAULT_FASTRTPS_PROFILES.xml").write_text(WORKING_DIRECTORY_PROFILE)
    env = {**os.environ, **HOSTILE}
    env.pop("ROS_DOMAIN_ID", None)  # vines run reserves a free one
    args = ["run", "--set", "duration=2.0", "--timeout", "60"]
    if mode == "--processes":
        args.append("--processes")
    code, err, sockets, shm = watch_run(args, env, tmp_path)
    assert code == 0, err

    with_sockets = {pid: s for pid, s in sockets.items() if s}
    assert len(with_sockets) >= processes, f"saw the sockets of {len(with_sockets)} processes"
    exposed = sorted(
        f"pid {pid} {where}"
        for pid, entries in with_sockets.items()
        for entry in entries
        if (where := off_loopback(*entry)) is not None
    )
    assert not exposed, f"sockets not on loopback: {exposed}"
    assert not shm, f"the run used Fast DDS shared memory: {sorted(shm)}"

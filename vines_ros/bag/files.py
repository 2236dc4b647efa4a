"""A bag on disk: which MCAP files and which metadata.yaml make it up, and whether its
writer closed them (every reader, ``vines bag check`` and ``vines bag salvage`` start here)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from vines_ros.bag.errors import SALVAGE_HINT, BagError, BrokenBagError
from vines_ros.bag.layout import METADATA_FILE
from vines_ros.bag.mcap_records import MCAP_MAGIC


def mcap_files(bag_dir: Path) -> list[Path]:
    """The ``.mcap`` storage files of a bag directory, sorted by name."""
    return sorted(p for p in bag_dir.glob("*.mcap") if p.is_file())


def is_complete_mcap(path: Path) -> bool:
    """Whether an MCAP file ends with its footer magic (its writer closed it)."""
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with path.open("rb") as stream:
        stream.seek(size - len(MCAP_MAGIC))
        return stream.read() == MCAP_MAGIC


def check_magic(stream: BinaryIO, path: Path) -> None:
    """:class:`BagError` unless ``stream`` (at its start) begins with the MCAP magic."""
    if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
        raise BagError(f"{path} is not an MCAP file (no MCAP magic at its start)")


def _check_magic(path: Path) -> None:
    try:
        with path.open("rb") as stream:
            check_magic(stream, path)
    except OSError as exc:
        raise BagError(f"cannot read {path}: {exc.strerror or exc}") from None


@dataclass
class BagFiles:
    """A bag on disk: the path as given, its MCAP files and its metadata.yaml (if any)."""

    shown: Path
    files: list[Path]
    metadata: Path | None
    directory: bool


def bag_files(path: str | Path) -> BagFiles:
    """The MCAP files of a bag directory (or ``metadata.yaml``) or of a bare ``.mcap``.

    :class:`BagError` for a missing path or a non-bag (the paths' own problems); damage,
    including a missing metadata.yaml, is left to the checks."""
    if not str(path).strip():
        raise BagError("the bag path is empty")
    shown = Path(path)
    if not shown.exists():
        raise BagError(f"no such bag: {shown}")
    bag = shown.parent if shown.is_file() and shown.name == METADATA_FILE else shown
    if bag.is_dir():
        files = mcap_files(bag)
        if not files:
            raise BagError(f"{bag} is not a rosbag2 MCAP bag: it holds no .mcap file")
        metadata = bag / METADATA_FILE
        result = BagFiles(shown, files, metadata if metadata.is_file() else None, True)
    else:
        result = BagFiles(shown, [bag], None, False)
    for file in result.files:
        _check_magic(file)
    return result


def require_closed(bag: BagFiles) -> None:
    """:class:`BrokenBagError` with the salvage command for a bag whose writer was killed."""
    for file in bag.files:
        if not is_complete_mcap(file):
            raise BrokenBagError(
                f"bag {bag.shown} is incomplete: {file.name} has no MCAP footer (the recorder "
                f"was killed before closing it, or the file's end is damaged); "
                f"{SALVAGE_HINT.format(path=bag.shown)}"
            )
    if bag.directory and bag.metadata is None:
        raise BrokenBagError(
            f"bag {bag.shown} has no metadata.yaml (the recorder was killed before closing "
            f"it); {SALVAGE_HINT.format(path=bag.shown)}"
        )

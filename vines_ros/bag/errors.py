"""The errors of reading and writing bags, and the hints their messages end with."""

from __future__ import annotations

from vines_msgs_py.errors import VinesError

SALVAGE_HINT = "recover its complete records with `vines bag salvage {path} OUTDIR`"
DAMAGE_HINT = (
    "`vines bag check {path}` shows the damage per chunk, "
    "`vines bag salvage {path} OUTDIR` recovers the intact chunks"
)


class BagError(VinesError):
    """The path is not a readable vines bag (the message says why)."""


class BrokenBagError(BagError):
    """The bag's writer did not close it (killed: no footer or no metadata.yaml), or a record
    inside it is damaged (a CRC, a length or metadata.yaml disagrees with the data)."""


class NotAVinesRunError(BagError):
    """The bag lacks what a backbone analysis needs (description, state, events, release)."""

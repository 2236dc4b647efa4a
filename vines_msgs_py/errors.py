"""The one exception family for user mistakes: the CLI prints these without a traceback."""


class VinesError(Exception):
    """A user-facing error (bad input, bad file, request that cannot be met)."""

"""The one exception family for user mistakes: the CLI prints these without a traceback."""


class VinesError(Exception):
    """A user-facing error (bad input, bad file, request that cannot be met).

    ``exit_code`` is what the ``vines`` command exits with: 2 for a bad request (the
    default), 1 for a request that was valid but failed while it ran."""

    exit_code = 2

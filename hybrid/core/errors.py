"""The one exception type a user sees.

Anything raised as :class:`HybridError` is an expected problem with the
user's input or machine: the CLI prints its message as one line and exits
with status 2. Every other exception is a bug and keeps its traceback.
"""


class HybridError(Exception):
    """A user-facing error: one line, exit code 2.

    ``fields`` names the settings the message is about, by their names in
    the Python API and in scene files (``resolution``, ``out``,
    ``shadow_map_size``); the message says them in words and never names a
    command-line option: the CLI, which knows its options, adds them
    (:func:`hybrid.cli.cli_message`).
    """

    def __init__(self, message, *, fields=()):
        super().__init__(message)
        self.fields = tuple(fields)


def one_line(text):
    """What a library said over several lines (a driver's log, a reader's advice), joined into one; blank and underline lines dropped."""
    lines = (line.strip() for line in str(text).splitlines())
    return "; ".join(line for line in lines if line and set(line) != {"="})


def unreadable(path, err):
    """The words for a file of the user's that exists but cannot be read (``err``, an OSError: a folder, no permission, EIO)."""
    return f"{path}: cannot read it ({err.strerror or err})"
